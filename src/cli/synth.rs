//! `mtdata synth`: synthetic datasets from the paper.

use std::path::PathBuf;

use mtdata::learn::dataset_from;

/// Write a synthetic dataset in the same Parquet schema `mtdata ingest` writes.
///
/// case1: the paper's Case 1 (Eqs. 14-15): two sequences of 100 steps, channels
/// case1.x1 and case1.x2, with t_k = (k - 50) / 50 * pi:
///   seq1: x1 = sin 2t,           x2 = sin t
///   seq2: x1 = sin 2t * cos 3t,  x2 = (sin 3t / 2t) (sin t / t) - 0.5
/// (at t = 0 seq2's x2 takes its limit, 1.0). Stamps are 100 ms apart.
///
/// Example: mtdata synth case1 -o case1.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Which dataset.
    #[arg(value_enum)]
    which: Which,
    /// The Parquet file to write.
    #[arg(short, long, value_name = "OUT.parquet")]
    output: PathBuf,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Which {
    Case1,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (data, name) = match args.which {
        Which::Case1 => (mtdata_learner::case1(), "case1"),
    };
    let metadata = vec![
        ("mtdata.version".to_owned(), mtdata::VERSION.to_owned()),
        ("mtdata.synth".to_owned(), name.to_owned()),
        (
            "mtdata.rate_hz".to_owned(),
            (1e9 / mtdata::learn::SYNTH_STEP_NS as f64).to_string(),
        ),
    ];
    let dataset = dataset_from(&data, metadata);
    dataset.write(&args.output)?;
    let rows: usize = dataset.sequences.iter().map(|s| s.len()).sum();
    println!(
        "wrote {}: {name}, {} sequences, {rows} rows, channels {}",
        args.output.display(),
        dataset.sequences.len(),
        dataset.channels.join(", ")
    );
    Ok(())
}
