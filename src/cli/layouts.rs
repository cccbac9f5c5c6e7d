//! `mtdata layouts`: the shipped layouts, and one printed to start from.

use std::io::Write;

use anyhow::bail;
use mtdata_dataset::layout::{ChannelLayout, SHIPPED, shipped, shipped_names, summary};

/// List the layouts built into mtdata, or print one.
///
/// A layout says which streams make up a dataset's vector, in which order, at what rate
/// (docs/guide/ingest.md). `ingest` uses icub43 for yarp sessions and icub43-ros for ROS
/// recordings unless given --layout. To describe another robot, start from the closest one:
///
///   mtdata layouts
///   mtdata layouts show ros-example > my-robot.toml
///   mtdata ingest demo.bag --layout my-robot.toml -o demo.parquet
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct LayoutsArgs {
    #[command(subcommand)]
    which: Option<LayoutsWhich>,
    /// Print the list as JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, clap::Subcommand)]
enum LayoutsWhich {
    /// Print a shipped layout's TOML, comments included.
    Show {
        /// The layout's name (see `mtdata layouts`).
        name: String,
    },
}

pub fn run(args: LayoutsArgs) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    if let Some(LayoutsWhich::Show { name }) = &args.which {
        let Some(text) = shipped(name) else {
            bail!(
                "no shipped layout `{name}`; the shipped ones are {}",
                shipped_names()
            );
        };
        out.write_all(text.as_bytes())?;
        return Ok(());
    }
    let mut rows = Vec::new();
    for (name, text) in SHIPPED {
        let layout = ChannelLayout::from_toml(text, name)?;
        rows.push((*name, layout, summary(text)));
    }
    if args.json {
        let list: Vec<serde_json::Value> = rows
            .iter()
            .map(|(name, layout, about)| {
                serde_json::json!({
                    "name": name,
                    "rate_hz": layout.rate_hz,
                    "channels": layout.column_names().len(),
                    "groups": layout.groups.iter().map(|g| g.name.as_str()).collect::<Vec<_>>(),
                    "about": about,
                })
            })
            .collect();
        writeln!(out, "{}", serde_json::to_string_pretty(&list)?)?;
        return Ok(());
    }
    for (name, layout, about) in &rows {
        let channels = match &layout.arrays {
            // An array layout's channels are the arrays' columns, known once read.
            Some(_) => "array dataset, channels from the arrays,".to_owned(),
            None => format!("{} channels", layout.column_names().len()),
        };
        writeln!(
            out,
            "{name:<12} {channels} at {} Hz\n    {about}",
            layout.rate_hz
        )?;
    }
    writeln!(
        out,
        "\n`mtdata layouts show NAME` prints one; save it and edit it for your robot."
    )?;
    Ok(())
}
