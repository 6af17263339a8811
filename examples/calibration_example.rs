//! Writes the worked calibration example: `programs/calibration-poses.csv` (the plan of
//! `pioneer-arm calibrate --plan 40 -o programs/calibration-poses.csv`) and
//! `programs/calibration-measurements.csv`, measurements of a synthetic perturbed arm at
//! those poses (fixed seed; see docs/calibration.md).
//!
//! `cargo run --example calibration_example` (from the repository root).

fn main() -> Result<(), String> {
    let (prog, meas) = calibration::synthetic::worked_example().map_err(|e| e.to_string())?;
    let write =
        |path: &str, text: &str| std::fs::write(path, text).map_err(|e| format!("{path}: {e}"));
    write("programs/calibration-poses.csv", &prog)?;
    write("programs/calibration-measurements.csv", &meas)?;
    println!("wrote programs/calibration-poses.csv and programs/calibration-measurements.csv");
    Ok(())
}
