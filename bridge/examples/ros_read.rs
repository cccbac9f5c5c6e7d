//! Times the two readers on one JointState topic without the polars-heavy
//! binary (`mtdata bench ros` does this plus plain rosbags in one run):
//!
//!     cargo run --release -p mtdata-bridge --example ros_read -- FILE.mcap TOPIC REPEATS
#![allow(clippy::unwrap_used)]

use std::time::Instant;

use mtdata_ingest::ros::{self, BagRequest, ReaderChoice, StampSource};

fn main() {
    mtdata_bridge::install();
    let args: Vec<String> = std::env::args().collect();
    let (path, topic) = (std::path::Path::new(&args[1]), args[2].clone());
    let repeats: usize = args[3].parse().unwrap();
    let request = BagRequest {
        joint_topics: vec![topic],
        string_topics: Vec::new(),
        image_topics: Vec::new(),
    };
    for (label, choice) in [
        ("native", ReaderChoice::Native),
        ("pyo3", ReaderChoice::Python),
    ] {
        let mut runs = Vec::new();
        let mut n = 0;
        for k in 0..=repeats {
            let start = Instant::now();
            let data = ros::read(path, &request, choice).unwrap();
            let batch = &data.joints[0];
            let names = batch.name_sets[0].clone();
            n = batch
                .select(&names, StampSource::Header, path)
                .unwrap()
                .len();
            if k > 0 {
                runs.push(start.elapsed().as_secs_f64());
            }
        }
        runs.sort_by(f64::total_cmp);
        let median = runs[runs.len() / 2];
        println!(
            "{label}: {n} messages, median {median:.4} s, {:.0} messages/s",
            n as f64 / median
        );
    }
}
