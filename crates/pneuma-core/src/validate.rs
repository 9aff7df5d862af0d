//! Physical and numerical validity of parameters: every value the model
//! divides by, takes a root or log of, or needs finite, is checked here with
//! the key path named, so no bad input reaches the integrator.

use crate::config::ConfigError;
use crate::params::{Cylinder, Params};

type Check = Result<(), ConfigError>;

/// A key path (`prefix.field`, or `prefix` alone), formatted only when an
/// error names it: every run of a sweep is validated, and the checks pass.
#[derive(Clone, Copy)]
struct Key<'a>(&'a str, &'a str);

impl<'a> From<&'a str> for Key<'a> {
    fn from(path: &'a str) -> Self {
        Key(path, "")
    }
}

impl std::fmt::Display for Key<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.1 {
            "" => f.write_str(self.0),
            field => write!(f, "{}.{field}", self.0),
        }
    }
}

fn finite<'a>(key: impl Into<Key<'a>>, v: f64) -> Check {
    let key = key.into();
    if v.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key.to_string(),
            v.to_string(),
            "must be a finite number",
        ))
    }
}

fn positive<'a>(key: impl Into<Key<'a>>, v: f64) -> Check {
    let key = key.into();
    finite(key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key.to_string(),
            v.to_string(),
            "must be positive",
        ))
    }
}

fn non_negative<'a>(key: impl Into<Key<'a>>, v: f64) -> Check {
    let key = key.into();
    finite(key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key.to_string(),
            v.to_string(),
            "must not be negative",
        ))
    }
}

fn within<'a>(key: impl Into<Key<'a>>, v: f64, lo: f64, hi: f64, what: &str) -> Check {
    let key = key.into();
    finite(key, v)?;
    if v > lo && v < hi {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key.to_string(),
            v.to_string(),
            format!("must lie in {what}"),
        ))
    }
}

fn cylinder(name: &str, c: &Cylinder, p_atm: f64, reference: f64) -> Check {
    let k = |field| Key(name, field);
    positive(k("area_cap"), c.area_cap)?;
    positive(k("area_rod"), c.area_rod)?;
    if c.area_rod > c.area_cap {
        return Err(ConfigError::invalid(
            k("area_rod").to_string(),
            c.area_rod.to_string(),
            format!(
                "rod-side area is larger than the cap-side area {} m^2",
                c.area_cap
            ),
        ));
    }
    positive(k("stroke"), c.stroke)?;
    positive(k("dead_length"), c.dead_length)?;
    positive(k("piston_mass"), c.piston_mass)?;
    finite(k("supply_pressure"), c.supply_pressure)?;
    if c.supply_pressure < p_atm {
        return Err(ConfigError::invalid(
            k("supply_pressure").to_string(),
            c.supply_pressure.to_string(),
            format!("below atmospheric pressure {p_atm} Pa (pressures are absolute)"),
        ));
    }
    non_negative(k("gain"), c.gain)?;
    if !(reference >= 0.0 && reference <= c.stroke) {
        return Err(ConfigError::invalid(
            "setpoint.target",
            reference.to_string(),
            format!(
                "this axis's share {reference} m lies outside its stroke [0, {}] m",
                c.stroke
            ),
        ));
    }
    let v = &c.valve;
    for (f, x) in [
        ("valve.c14", v.c14),
        ("valve.c45", v.c45),
        ("valve.c23", v.c23),
        ("valve.c12", v.c12),
    ] {
        non_negative(k(f), x)?;
    }
    within(
        k("valve.critical_ratio"),
        v.critical_ratio,
        0.0,
        1.0,
        "(0, 1)",
    )?;
    within(
        k("valve.laminar_ratio"),
        v.laminar_ratio,
        v.critical_ratio,
        1.0,
        "(critical_ratio, 1)",
    )?;
    positive(k("valve.max_voltage"), v.max_voltage)?;
    non_negative(k("valve.dead_band"), v.dead_band)?;
    if v.dead_band >= v.max_voltage {
        return Err(ConfigError::invalid(
            k("valve.dead_band").to_string(),
            v.dead_band.to_string(),
            "must be below valve.max_voltage",
        ));
    }
    non_negative(k("valve.time_constant"), v.time_constant)?;
    let f = &c.friction;
    non_negative(k("friction.viscous"), f.viscous)?;
    non_negative(k("friction.coulomb"), f.coulomb)?;
    non_negative(k("friction.stribeck"), f.stribeck)?;
    positive(k("friction.stribeck_velocity"), f.stribeck_velocity)?;
    finite(k("friction.stribeck_exponent"), f.stribeck_exponent)?;
    if f.stribeck_exponent < 1.0 {
        return Err(ConfigError::invalid(
            k("friction.stribeck_exponent").to_string(),
            f.stribeck_exponent.to_string(),
            "must be at least 1 (below 1 the friction slope is infinite at rest)",
        ));
    }
    non_negative(k("friction.seal_coefficient"), f.seal_coefficient)?;
    positive(k("friction.sign_velocity"), f.sign_velocity)
}

impl Params {
    /// Checks every value; the error names the key path and the reason.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = &self.gas;
        finite("gas.kappa", g.kappa)?;
        if g.kappa <= 1.0 {
            return Err(ConfigError::invalid(
                "gas.kappa",
                g.kappa.to_string(),
                "must exceed 1",
            ));
        }
        positive("gas.gas_constant", g.gas_constant)?;
        positive("gas.temperature", g.temperature)?;
        positive("gas.reference_density", g.reference_density)?;
        positive("gas.atmospheric_pressure", g.atmospheric_pressure)?;
        non_negative("barrel_mass_b", self.barrel_mass_b)?;
        non_negative("load_mass", self.load_mass)?;
        finite("setpoint.target", self.setpoint.target)?;
        finite("setpoint.split", self.setpoint.split)?;
        if !(0.0..=1.0).contains(&self.setpoint.split) {
            return Err(ConfigError::invalid(
                "setpoint.split",
                self.setpoint.split.to_string(),
                "must lie in [0, 1]",
            ));
        }
        let (ra, rb) = crate::model::split_reference(self.setpoint.target, self.setpoint.split);
        cylinder("cylinder_a", &self.cylinder_a, g.atmospheric_pressure, ra)?;
        cylinder("cylinder_b", &self.cylinder_b, g.atmospheric_pressure, rb)?;
        positive("end_stops.stiffness", self.end_stops.stiffness)?;
        non_negative("end_stops.damping", self.end_stops.damping)?;
        let s = &self.simulation;
        positive("simulation.t_end", s.t_end)?;
        within("simulation.rtol", s.rtol, 0.0, 1.0, "(0, 1)")?;
        positive("simulation.atol_position", s.atol_position)?;
        within(
            "simulation.settling_band",
            s.settling_band,
            0.0,
            1.0,
            "(0, 1)",
        )?;
        if s.max_steps == 0 {
            return Err(ConfigError::invalid(
                "simulation.max_steps",
                "0",
                "must be at least 1",
            ));
        }
        non_negative("simulation.max_wall_time", s.max_wall_time)
    }
}
