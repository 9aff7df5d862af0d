//! A run's record as bytes that read back bit for bit: every number as
//! its bits (no text), integers and lengths in bincode's variable-length
//! form. Packed chunks travel this way from a worker ([`crate::chunks`]),
//! and a reordered sweep keeps a record that waits for its turn this way
//! ([`crate::runner`]): about 125 bytes for a run of one simulation,
//! against about 500 in a [`RunRecord`]'s allocations (the metrics:
//! [`pack_metrics`]).

use crate::chunks::ChunkError;
use crate::runner::{RunRecord, SimRecord};
use pneuma_core::{FailureKind, Status};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// The packed form of a simulation record.
#[derive(Serialize, Deserialize)]
struct PackedSim<'a> {
    condition: u64,
    /// [`pack_metrics`] of the metrics.
    metrics: Cow<'a, [u8]>,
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
            metrics: Cow::Owned(pack_metrics(&sim.metrics)),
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
        let metrics = unpack_metrics(&self.metrics)?;
        if metrics.len() != pneuma_core::METRICS.len() {
            return Err(ChunkError::BadPack(format!(
                "{} metrics, this build has {}",
                metrics.len(),
                pneuma_core::METRICS.len()
            )));
        }
        Ok(SimRecord {
            condition: self.condition as usize,
            metrics,
            counters: self.counters,
            status,
        })
    }
}

/// What a metric's nibble says of its value (see [`pack_metrics`]).
mod tag {
    pub const NONE: u8 = 0;
    /// The same bits as the metric before it.
    pub const SAME: u8 = 1;
    /// +0.0.
    pub const ZERO: u8 = 2;
    /// 1.0.
    pub const ONE: u8 = 3;
    /// Its eight bytes follow.
    pub const VALUE: u8 = 4;
}

/// `metrics` in fewer bytes, read back bit for bit: their number (a
/// byte or three), a nibble a metric, then the eight bytes of those that
/// are neither missing, nor a flag's 0 or 1, nor the same bits as the
/// metric before them (a shown value beside its `_raw` one): about 115
/// bytes for [`pneuma_core::METRICS`]'s 20 instead of 180.
fn pack_metrics(metrics: &[Option<f64>]) -> Vec<u8> {
    let n = metrics.len();
    let mut out = Vec::with_capacity(3 + n.div_ceil(2) + 8 * n);
    let mut count = Vec::new();
    bincode::Options::serialize_into(encoding(), &mut count, &(n as u64))
        .expect("a count packs into memory");
    out.extend_from_slice(&count);
    let head = out.len();
    out.resize(head + n.div_ceil(2), 0);
    let mut before = None;
    for (i, m) in metrics.iter().enumerate() {
        let bits = m.map(f64::to_bits);
        let t = match bits {
            None => tag::NONE,
            Some(b) if Some(b) == before => tag::SAME,
            Some(b) if b == 0.0f64.to_bits() => tag::ZERO,
            Some(b) if b == 1.0f64.to_bits() => tag::ONE,
            Some(b) => {
                out.extend_from_slice(&b.to_le_bytes());
                tag::VALUE
            }
        };
        out[head + i / 2] |= t << (4 * (i % 2));
        before = bits;
    }
    out
}

/// The metrics [`pack_metrics`] packed.
fn unpack_metrics(bytes: &[u8]) -> Result<Vec<Option<f64>>, ChunkError> {
    let bad = |what: &str| ChunkError::BadPack(format!("metrics: {what}"));
    let mut rest = bytes;
    let n: u64 = bincode::Options::deserialize_from(encoding(), &mut rest)
        .map_err(|e| bad(&e.to_string()))?;
    let n = usize::try_from(n).map_err(|_| bad("count"))?;
    let (tags, mut values) = rest
        .split_at_checked(n.div_ceil(2))
        .ok_or_else(|| bad("cut short"))?;
    let mut metrics = Vec::with_capacity(n);
    let mut before: Option<f64> = None;
    for i in 0..n {
        let m = match (tags[i / 2] >> (4 * (i % 2))) & 0xf {
            tag::NONE => None,
            tag::SAME => Some(before.ok_or_else(|| bad("a repeat of nothing"))?),
            tag::ZERO => Some(0.0),
            tag::ONE => Some(1.0),
            tag::VALUE => {
                let (eight, after) = values
                    .split_first_chunk::<8>()
                    .ok_or_else(|| bad("cut short"))?;
                values = after;
                Some(f64::from_bits(u64::from_le_bytes(*eight)))
            }
            t => return Err(bad(&format!("tag {t}"))),
        };
        metrics.push(m);
        before = m;
    }
    if !values.is_empty() {
        return Err(bad("bytes left over"));
    }
    Ok(metrics)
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
    fn metrics_pack_in_fewer_bytes_and_read_back_bit_for_bit() {
        let odd = [
            None,
            Some(0.0),
            Some(0.0),
            Some(-0.0),
            Some(1.0),
            Some(1.0),
            None,
            None,
            Some(f64::NAN),
            Some(f64::NAN),
            Some(-f64::NAN),
            Some(f64::INFINITY),
            Some(2.5e-300),
            Some(2.5e-300),
        ];
        let bits = |m: &[Option<f64>]| m.iter().map(|v| v.map(f64::to_bits)).collect::<Vec<_>>();
        for metrics in [&odd[..], &odd[..13], &[], &[Some(3.0); 300]] {
            let packed = pack_metrics(metrics);
            let back = unpack_metrics(&packed).unwrap();
            assert_eq!(bits(&back), bits(metrics));
        }
        // 14 values: 1 count byte, 7 of nibbles, 5 values of 8 bytes.
        assert_eq!(pack_metrics(&odd).len(), 1 + 7 + 5 * 8);
        // Cut short, or with bytes left over, it is refused.
        let packed = pack_metrics(&odd);
        assert!(unpack_metrics(&packed[..packed.len() - 1]).is_err());
        assert!(unpack_metrics(&[packed.as_slice(), &[0]].concat()).is_err());
    }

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
