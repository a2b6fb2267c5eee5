//! `inchworm log2csv`: a session log (MCAP) as the measurement CSV of `FORMAT.md`, so that
//! `inchworm diagnose` runs on it.

use crate::write_file;
use clap::Args;
use inchworm::hardware::{log_to_measurements, read_log, ExportOptions};
use std::path::PathBuf;

/// Arguments of `inchworm log2csv`.
#[derive(Args, Debug)]
pub struct Log2CsvArgs {
    /// The session log (MCAP) of `inchworm replay`
    #[arg(value_name = "FILE.mcap")]
    pub log: PathBuf,
    /// Output directory (created): train.csv and test.csv (a later time block)
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Every frame a shot, not only the frames at the end of each ramp (held voltages)
    #[arg(long)]
    pub all_frames: bool,
    /// Share of the shots (in time order) in train.csv
    #[arg(long, default_value_t = 0.5)]
    pub train_fraction: f64,
    /// Keep every K-th selected frame
    #[arg(long, default_value_t = 1, value_name = "K")]
    pub stride: usize,
}

/// Runs `inchworm log2csv`.
pub fn run(a: Log2CsvArgs) -> inchworm::Result<()> {
    let log = read_log(&a.log)?;
    if log.truncated {
        eprintln!("warning: {} ends inside a record (the session was killed); using what precedes it", a.log.display());
    }
    let options = ExportOptions { all_frames: a.all_frames, train_fraction: a.train_fraction, stride: a.stride };
    let (train, test) = log_to_measurements(&log, &options)?;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| inchworm::Error::file(a.out.display(), format!("cannot create: {e}")))?;
    write_file(&a.out.join("train.csv"), &inchworm::measure::write_csv(&train))?;
    write_file(&a.out.join("test.csv"), &inchworm::measure::write_csv(&test))?;
    outln!(
        "wrote train.csv ({} shots, {} points) and test.csv ({} shots, {} points) to {} from {} log records",
        train.shot_count(),
        train.point_count(),
        test.shot_count(),
        test.point_count(),
        a.out.display(),
        log.records.len()
    );
    Ok(())
}
