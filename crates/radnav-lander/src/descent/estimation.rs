//! Step 4's estimates: after the last beam of a cycle, the velocity vector (SPEC A.5) and
//! the surface (SPEC A.6) from the cycle's range rates and ranges.

use radnav_core::InstrumentVector;

use super::{BeamState, CycleRecord, Descent, SurfaceMethod, MAX_BEAMS};
use crate::sim_error::SimError;
use crate::surface::{lsq_plane, seed_normal, SeedVariant};
use crate::velocity::solve_velocity;

/// The latest cycle estimates the predictions propagate with.
pub(super) struct Estimates {
    /// The latest velocity estimate (instrument frame).
    pub(super) velocity: Option<InstrumentVector>,
    /// The latest surface normal (instrument frame; the x axis before the first).
    pub(super) normal: InstrumentVector,
}

impl Descent {
    /// The cycle's estimates (SPEC A.5, A.6) and the truth at its epoch `t`.
    pub(super) fn estimate(
        &self,
        st: &[BeamState; MAX_BEAMS],
        cycle: u64,
        t: f64,
        f: usize,
        est: &mut Estimates,
    ) -> Result<CycleRecord, SimError> {
        let p = &self.params;
        let beams = &p.beams;
        let nb = beams.len();
        let rates: Vec<Option<f64>> = st.iter().take(nb).map(|s| s.cycle_rate).collect();
        let vel = solve_velocity(beams, &rates).ok();
        if let Some(v) = &vel {
            est.velocity = Some(v.velocity_mps);
        }
        let mut normal = est.normal;
        let n_iter = if p.processing.propagate_to_epoch && vel.is_some() {
            3
        } else {
            1
        };
        let mut surface = None;
        for _ in 0..n_iter {
            let ranges: Vec<Option<f64>> = st
                .iter()
                .take(nb)
                .enumerate()
                .map(|(i, s)| {
                    s.cycle_range.map(|(d, ti)| match &vel {
                        Some(v) if p.processing.propagate_to_epoch => {
                            let c = -normal.dot(beams.u(i));
                            if c > 0.0 {
                                d + normal.dot(v.velocity_mps) / c * (t - ti)
                            } else {
                                d
                            }
                        }
                        _ => d,
                    })
                })
                .collect();
            let est = match p.processing.surface_method {
                SurfaceMethod::Seed => seed_normal(beams, &ranges, SeedVariant::Corrected),
                SurfaceMethod::SeedLiteral => seed_normal(beams, &ranges, SeedVariant::Literal),
                SurfaceMethod::Lsq => lsq_plane(beams, &ranges),
            };
            match est {
                Ok(e) => {
                    normal = e.normal;
                    surface = Some(e);
                }
                Err(_) => {
                    surface = None;
                    break;
                }
            }
        }
        if let Some(s) = &surface {
            est.normal = s.normal;
        }
        let state = self.trajectory.state(t);
        let att = self.trajectory.attitude();
        let truth = p.terrain.truth_below(state.position_m);
        Ok(CycleRecord {
            cycle,
            t_s: t,
            altitude_m: state.position_m.x(),
            freq: f,
            velocity_mps: vel.as_ref().map(|v| v.velocity_mps),
            error_velocity_mps: vel.as_ref().and_then(|v| v.error_velocity_mps),
            true_velocity_mps: att.to_instrument(state.velocity_mps),
            surface,
            true_normal: truth.map(|(n, _)| att.to_instrument(n)),
            true_height_m: truth.map(|(_, h)| h),
        })
    }
}
