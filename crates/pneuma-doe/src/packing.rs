//! A run's record as bytes that read back bit for bit: every number as
//! its bits (no text), integers and lengths in bincode's variable-length
//! form. Packed chunks travel this way from a worker ([`crate::chunks`]),
//! and a reordered sweep keeps a record that waits for its turn this way
//! ([`crate::runner`]): about 190 bytes for a run of one simulation,
//! against about 500 in a [`RunRecord`]'s allocations.

use crate::chunks::ChunkError;
use crate::runner::{RunRecord, SimRecord};
use pneuma_core::{FailureKind, Status};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// The packed form of a simulation record.
#[derive(Serialize, Deserialize)]
struct PackedSim<'a> {
    condition: u64,
    metrics: Cow<'a, [Option<f64>]>,
    counters: [u64; 3],
    /// 0 ok, 1 not settled, 2 failed, 3 failed on the wall clock.
    status: u8,
    reason: Cow<'a, str>,
}

impl<'a> PackedSim<'a> {
    fn of(sim: &'a SimRecord) -> PackedSim<'a> {
        let (status, reason) = match &sim.status {
            Status::Ok => (0, ""),
            Status::NotSettled => (1, ""),
            Status::Failed { kind, reason } => (
                2 + u8::from(*kind == FailureKind::WallClock),
                reason.as_str(),
            ),
        };
        PackedSim {
            condition: sim.condition as u64,
            metrics: Cow::Borrowed(&sim.metrics),
            counters: sim.counters,
            status,
            reason: Cow::Borrowed(reason),
        }
    }

    fn into_record(self) -> Result<SimRecord, ChunkError> {
        let kind = |kind| Status::Failed {
            kind,
            reason: self.reason.to_string(),
        };
        let status = match self.status {
            0 => Status::Ok,
            1 => Status::NotSettled,
            2 => kind(FailureKind::Other),
            3 => kind(FailureKind::WallClock),
            s => return Err(ChunkError::BadPack(format!("status code {s}"))),
        };
        if self.metrics.len() != pneuma_core::METRICS.len() {
            return Err(ChunkError::BadPack(format!(
                "{} metrics, this build has {}",
                self.metrics.len(),
                pneuma_core::METRICS.len()
            )));
        }
        Ok(SimRecord {
            condition: self.condition as usize,
            metrics: self.metrics.into_owned(),
            counters: self.counters,
            status,
        })
    }
}

/// bincode with variable-length integers: run numbers, lengths, counters
/// and codes take a byte or three, not eight; a float keeps its eight
/// bytes, its bits.
fn encoding() -> impl bincode::Options {
    bincode::DefaultOptions::new()
}

/// Appends `rec` to `out`.
pub(crate) fn pack_into(rec: &RunRecord, out: &mut Vec<u8>) -> Result<(), ChunkError> {
    use bincode::Options;
    let sims: Vec<PackedSim> = rec.sims.iter().map(PackedSim::of).collect();
    encoding()
        .serialize_into(out, &(rec.run as u64, sims))
        .map_err(|e| ChunkError::BadPack(e.to_string()))
}

/// The record at the start of `rest`, which then starts after it.
pub(crate) fn unpack_from(rest: &mut &[u8]) -> Result<RunRecord, ChunkError> {
    use bincode::Options;
    let (run, sims): (u64, Vec<PackedSim>) = encoding()
        .deserialize_from(rest)
        .map_err(|e| ChunkError::BadPack(e.to_string()))?;
    let sims = sims
        .into_iter()
        .map(PackedSim::into_record)
        .collect::<Result<_, _>>()?;
    let run = usize::try_from(run).unwrap_or(usize::MAX);
    Ok(RunRecord { run, sims })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_status_packs_and_reads_back() {
        let budget = pneuma_core::SimulationError::WallClockBudget {
            t: 0.1,
            limit: 1e-3,
        };
        let mut ok =
            crate::chunks::run_all(&crate::test_studies::tiny_l4(), false)[0].sims[0].clone();
        ok.metrics[0] = Some(-0.0);
        let mut not_settled = ok.clone();
        not_settled.status = Status::NotSettled;
        let sims = [
            ok,
            not_settled,
            SimRecord::failed(2, "solver failed: \"x\"".into()),
            SimRecord {
                status: Status::of_error(&budget),
                ..SimRecord::failed(3, String::new())
            },
        ];
        for sim in sims {
            let rec = RunRecord {
                run: 5,
                sims: vec![sim.clone()],
            };
            let mut bytes = Vec::new();
            pack_into(&rec, &mut bytes).unwrap();
            let back = unpack_from(&mut &bytes[..]).unwrap();
            assert_eq!(back.run, 5);
            let back = back.sims.into_iter().next().unwrap();
            assert_eq!(back, sim);
            assert_eq!(
                back.metrics[0].map(f64::to_bits),
                sim.metrics[0].map(f64::to_bits)
            );
        }
    }
}
