//! Small studies the unit tests of several modules share.

use crate::study::Study;

/// An L4 over the two strokes, a short horizon: four quick runs.
pub(crate) const TINY_L4: &str = r#"
[study]
name = "tiny"
design = "L4"
t_end = 0.5
[[factor]]
name = "A"
parameters = "cylinder_a.stroke"
levels = [0.1, 0.2]
[[factor]]
name = "B"
parameters = "cylinder_b.stroke"
levels = [0.1, 0.2]
"#;

/// [`TINY_L4`] parsed.
pub(crate) fn tiny_l4() -> Study {
    Study::from_toml(TINY_L4, std::path::Path::new(".")).expect("TINY_L4 parses")
}
