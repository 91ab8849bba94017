//! `fullcar validate`: the built-in ensemble through the CPU reference and the
//! GPU, a table of deviations by member class, and a verdict.

use crate::analysis::validate::{
    builtin_cases, compare, stage, ClassRow, CHAOTIC_BOX_REL_TOL, PERIODIC_MAX_ABS_REL_TOL,
    PERIODIC_POINT_TOL,
};
use crate::backend::gpu::{GpuBackend, GpuOptions};
use crate::backend::CpuBackend;
use crate::cli::args::{CommonArgs, ValidateArgs};
use crate::cli::settings::{precision, require_positive};
use crate::ensemble::{member_steps, Backend};
use crate::output::progress::Bar;
use anyhow::{bail, Context, Result};

fn cell(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.2e}"))
}

fn print_table(rows: &[ClassRow]) {
    println!(
        "{:<26} {:>7}  {:>14}  {:>14}  {:>12}  verdict",
        "class", "members", "max|q| rel dev", "Poincare dev", "box rel dev"
    );
    for r in rows {
        println!(
            "{:<26} {:>7}  {:>14}  {:>14}  {:>12}  {}",
            r.class,
            r.members,
            cell(r.max_abs_dev),
            cell(r.point_dev),
            cell(r.box_dev),
            if r.pass { "pass" } else { "FAIL" }
        );
    }
}

pub fn run(common: &CommonArgs, args: &ValidateArgs) -> Result<()> {
    if common.config.is_some() || !common.sets.is_empty() {
        bail!("validate runs a built-in ensemble; --config and --set do not apply");
    }
    require_positive("--recorded", args.recorded)?;
    if args.per_set == 0 {
        bail!("--per-set = 0 must be at least 1");
    }
    let cases = builtin_cases(args.per_set);
    let mut st = stage(&cases, args.transient, args.recorded);
    st.schedule.dt_max = common.dt_max;
    st.schedule.min_steps = common.min_steps;
    let mut gpu = GpuBackend::new(GpuOptions {
        precision: precision(args.precision),
        ..Default::default()
    })
    .context("validate compares the GPU with the CPU and needs a GPU adapter")?;
    let mut cpu = CpuBackend::new(0)?;
    let total = member_steps(&st);
    let run = |b: &mut dyn Backend, label: &str| -> Result<_> {
        let bar = Bar::new(total, label);
        let r = b.run(&st, &bar)?;
        bar.finish();
        Ok(r)
    };
    let reference = run(&mut cpu, "cpu f64")?;
    let tested = run(&mut gpu, "gpu")?;
    println!(
        "{} members: reference {} vs {}",
        cases.len(),
        cpu.describe(),
        gpu.describe()
    );
    println!(
        "tolerances: periodic max|q| {PERIODIC_MAX_ABS_REL_TOL:e} relative and Poincare points {PERIODIC_POINT_TOL:e} m; aperiodic bounding box {CHAOTIC_BOX_REL_TOL}"
    );
    let rows = compare(&cases, &reference, &tested);
    print_table(&rows);
    if rows.iter().all(|r| r.pass) {
        println!("verdict: PASS");
        Ok(())
    } else {
        bail!("validation FAILED: the GPU differs from the CPU reference beyond tolerance")
    }
}
