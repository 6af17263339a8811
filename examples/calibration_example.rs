//! Writes the worked calibration examples: `programs/calibration-poses.csv` (the plan of
//! `pioneer-arm calibrate --plan 40 -o programs/calibration-poses.csv`) and
//! `programs/calibration-measurements.csv`, measurements of a synthetic perturbed arm at
//! those poses (fixed seed; see docs/calibration.md); and the SO-101's,
//! `programs/so101-calibration-poses.csv` and `programs/so101-calibration-measurements.csv`
//! (docs/other-arms.md).
//!
//! `cargo run --example calibration_example` (from the repository root).

fn main() -> Result<(), String> {
    let (prog, meas) = calibration::synthetic::worked_example().map_err(|e| e.to_string())?;
    let write =
        |path: &str, text: &str| std::fs::write(path, text).map_err(|e| format!("{path}: {e}"));
    write("programs/calibration-poses.csv", &prog)?;
    write("programs/calibration-measurements.csv", &meas)?;
    let so101 = arm::chain::ChainArm::from_toml_str(
        include_str!("../programs/arms/so101.toml"),
        "programs/arms/so101.toml",
    )
    .map_err(|e| e.to_string())?;
    let (prog, meas) =
        calibration::chain::synthetic::so101_worked_example(&so101).map_err(|e| e.to_string())?;
    write("programs/so101-calibration-poses.csv", &prog)?;
    write("programs/so101-calibration-measurements.csv", &meas)?;
    println!(
        "wrote programs/calibration-poses.csv, programs/calibration-measurements.csv, \
         programs/so101-calibration-poses.csv and programs/so101-calibration-measurements.csv"
    );
    Ok(())
}
