//! The trial's fast path against its general engine, in CPU time per slot.

use super::{header, Args, Opt, Table};
use crate::cpu::cpu_ns;
use radnav_lander::descent::DescentParams;
use radnav_lander::noise::RangeNoise;
use radnav_lander::trial::{Trial, TrialMethod, TrialSetup};
use std::fmt::Write as _;

fn timing(a: &Args) -> Result<String, String> {
    let descents: u64 = a.get("descents")?;
    let sigma_rel: f64 = a.get("sigma-rel")?;
    let rate: f64 = a.get("rate")?;
    let mut params = DescentParams::paper_2mps();
    params.trajectory.descent_rate_mps = rate;
    params.noise.range = RangeNoise::Relative { sigma_rel };
    let t = Trial::new(TrialSetup {
        params,
        method: TrialMethod::Seed,
    })
    .map_err(|e| e.to_string())?;
    let slots = (descents * t.descent().slot_count()) as f64;
    let now = || cpu_ns().ok_or("no /proc/thread-self/schedstat (Linux only)");
    let mut fast = t.empty_counts();
    let t0 = now()?;
    for r in 0..descents {
        t.fly(3, r, &mut fast).map_err(|e| e.to_string())?;
    }
    let t1 = now()?;
    let mut general = t.empty_counts();
    for r in 0..descents {
        t.fly_general(3, r, &mut general)
            .map_err(|e| e.to_string())?;
    }
    let t2 = now()?;
    if fast != general {
        return Err("the fast path's counts differ from the general engine's".into());
    }
    let ns = |d: u64| d as f64 / slots;
    let mut out = header(&["engine", "CPU ns per slot", "descents", "slots"]);
    for (name, d) in [
        ("fast path (`Trial::fly`)", t1 - t0),
        ("general engine (`Trial::fly_general`)", t2 - t1),
    ] {
        let _ = writeln!(out, "| {name} | {:.1} | {descents} | {slots} |", ns(d));
    }
    let _ = writeln!(
        out,
        "\nSpeed-up {:.2}×; the two engines' counts are identical.",
        (t2 - t1) as f64 / (t1 - t0) as f64
    );
    Ok(out)
}

pub(super) const TIMING: Table = Table {
    name: "trial-timing",
    title: "Trial: the fast path against the general engine",
    about: "The `paper-2mps` model with the seed resolver, σ_rel and the descent rate as \
given, seed 3, one thread; CPU time of the thread (/proc/thread-self/schedstat) per slot \
of the descents flown. The counts of both engines are compared and must be equal.",
    opts: &[
        Opt {
            key: "descents",
            default: "8",
            help: "descents flown by each engine",
        },
        Opt {
            key: "sigma-rel",
            default: "0.01",
            help: "relative range noise σ_rel",
        },
        Opt {
            key: "rate",
            default: "2",
            help: "descent rate, m/s",
        },
    ],
    run: timing,
};
