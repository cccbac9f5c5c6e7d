//! A folder of dataset files read as one dataset: what Ray Data's
//! `write_parquet`, Spark or a hand-split collection leave behind.
//!
//! The files are read in name order. A sequence may be split over files
//! (a writer may cut a block anywhere): its parts are put back in stamp
//! order, and parts that overlap in time are refused. The files must agree
//! on channels, rate, layout and command columns. Their `mtdata.sources`
//! lists are joined, and kept only when they name the recording of every
//! sequence: a writer that merges blocks into a file (Ray does) keeps one
//! block's footer per file, and a partial list would misstate where the
//! rows came from.

use std::path::{Path, PathBuf};

use crate::dataset::{Dataset, Sequence};
use crate::error::{Error, Result};

impl Dataset {
    /// A dataset file, or a folder of them read as one ([`Dataset::read_dir`]):
    /// what [`Dataset::read`] reads, under the name it had before `read`
    /// took folders too.
    pub fn read_any(path: &Path) -> Result<Dataset> {
        Dataset::read(path)
    }

    /// The `.parquet` files of `dir` (not its subfolders) as one dataset.
    pub fn read_dir(dir: &Path) -> Result<Dataset> {
        let fail = |path: &Path, message: String| Error::Dataset {
            path: path.to_path_buf(),
            message,
        };
        let io = |error| Error::Io {
            path: dir.to_path_buf(),
            error,
        };
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io)?
            .map(|e| e.map(|e| e.path()).map_err(io))
            .collect::<Result<Vec<_>>>()?
            .into_iter()
            .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "parquet"))
            .collect();
        files.sort();
        let Some(first) = files.first() else {
            return Err(fail(
                dir,
                "the folder holds no .parquet files; give a dataset file or the folder a writer filled".into(),
            ));
        };
        let head = Dataset::read(first)?;
        let mut parts: Vec<Vec<Sequence>> = Vec::new();
        let mut sources: Vec<serde_json::Value> = Vec::new();
        let mut add = |dataset: Dataset, sources: &mut Vec<serde_json::Value>| {
            if let Some(serde_json::Value::Array(list)) = dataset.meta.sources {
                sources.extend(list);
            }
            for seq in dataset.sequences {
                match parts.iter_mut().find(|p| p[0].id == seq.id) {
                    Some(p) => p.push(seq),
                    None => parts.push(vec![seq]),
                }
            }
        };
        let channels = head.channels.clone();
        let meta = head.meta.clone();
        add(head, &mut sources);
        for file in &files[1..] {
            let next = Dataset::read(file)?;
            if next.channels != channels {
                return Err(fail(
                    file,
                    format!(
                        "its channels differ from those of {} ({} against {}); a folder read as one dataset needs the same columns in every file",
                        first.display(),
                        next.channels.len(),
                        channels.len()
                    ),
                ));
            }
            let m = &next.meta;
            let agree = m.rate_hz == meta.rate_hz
                && m.layout_name == meta.layout_name
                && m.command_columns == meta.command_columns
                && m.encoder == meta.encoder;
            if !agree {
                return Err(fail(
                    file,
                    format!(
                        "its rate, layout or command columns differ from those of {}; ingest the recordings with the same settings",
                        first.display()
                    ),
                ));
            }
            add(next, &mut sources);
        }
        let mut sequences = Vec::with_capacity(parts.len());
        for mut split in parts {
            split.sort_by_key(|s| s.stamp_ns.first().copied().unwrap_or(i64::MIN));
            let mut seq = split.remove(0);
            for part in split {
                let (end, start) = (seq.stamp_ns.last(), part.stamp_ns.first());
                if let (Some(end), Some(start)) = (end, start)
                    && start <= end
                {
                    return Err(fail(
                        dir,
                        format!(
                            "sequence `{}` appears in two files with overlapping stamps; each sequence may be split over files, not repeated",
                            seq.id
                        ),
                    ));
                }
                seq.stamp_ns.extend(part.stamp_ns);
                seq.values.extend(part.values);
            }
            sequences.push(seq);
        }
        let mut meta = meta;
        let named = |id: &str| {
            sources.iter().any(|s| {
                s["sequences"]
                    .as_array()
                    .is_some_and(|list| list.iter().any(|q| q["id"] == id))
            })
        };
        let complete = sequences.iter().all(|s| named(&s.id));
        meta.sources = complete.then_some(serde_json::Value::Array(sources));
        Ok(Dataset {
            channels,
            sequences,
            meta,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::meta::Meta;

    fn seq(id: &str, stamps: std::ops::Range<i64>) -> Sequence {
        Sequence {
            id: id.into(),
            command: None,
            split: None,
            stamp_ns: stamps.clone().collect(),
            values: stamps.map(|s| s as f64).collect(),
            frames: Vec::new(),
        }
    }

    fn file(dir: &Path, name: &str, channels: &[&str], sequences: Vec<Sequence>) {
        let meta = Meta {
            rate_hz: Some(10.0),
            ..Meta::new()
        };
        let dataset = Dataset {
            channels: channels.iter().map(|c| (*c).to_owned()).collect(),
            sequences,
            meta,
        };
        dataset.write(&dir.join(name)).expect("write");
    }

    fn message(dir: &Path) -> String {
        match Dataset::read_dir(dir) {
            Ok(_) => panic!("{} was read", dir.display()),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn a_sequence_split_over_files_is_put_back_in_stamp_order() {
        let dir = tempfile::tempdir().expect("tempdir");
        file(
            dir.path(),
            "b.parquet",
            &["x"],
            vec![seq("s", 0..3), seq("t", 0..2)],
        );
        file(dir.path(), "a.parquet", &["x"], vec![seq("s", 3..5)]);
        let whole = Dataset::read_dir(dir.path()).expect("read");
        let ids: Vec<&str> = whole.sequences.iter().map(|s| s.id.as_str()).collect();
        assert_eq!(ids, ["s", "t"]);
        assert_eq!(whole.sequences[0].stamp_ns, [0, 1, 2, 3, 4]);
        assert_eq!(whole.sequences[0].values, [0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(whole.meta.rate_hz, Some(10.0));
        // No file names the recordings, so the joined dataset claims none.
        assert_eq!(whole.meta.sources, None);
    }

    #[test]
    fn bad_folders_are_refused_with_what_to_fix() {
        let empty = tempfile::tempdir().expect("tempdir");
        assert!(message(empty.path()).contains("holds no .parquet files"));

        let mixed = tempfile::tempdir().expect("tempdir");
        file(mixed.path(), "a.parquet", &["x"], vec![seq("s", 0..3)]);
        file(mixed.path(), "b.parquet", &["y"], vec![seq("t", 0..3)]);
        let m = message(mixed.path());
        assert!(
            m.contains("channels differ") && m.contains("b.parquet"),
            "{m}"
        );

        let twice = tempfile::tempdir().expect("tempdir");
        file(twice.path(), "a.parquet", &["x"], vec![seq("s", 0..3)]);
        file(twice.path(), "b.parquet", &["x"], vec![seq("s", 2..4)]);
        assert!(message(twice.path()).contains("overlapping stamps"));

        let junk = tempfile::tempdir().expect("tempdir");
        std::fs::write(junk.path().join("a.parquet"), b"not parquet").expect("write");
        assert!(message(junk.path()).contains("a.parquet"));
    }
}
