//! Finding port folders in a session and reading them from disk: the thin
//! file layer over the byte parsers.

use std::path::{Path, PathBuf};

use super::data::{DataLog, ParseOptions, ReadError, Samples, read_data_log};
use super::info::{InfoLog, parse_info_log};
use crate::error::{Error, Problem, Result};
use crate::stream::NumericStream;

/// One dumper folder: `info.log` read, `data.log` not yet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Port {
    /// The folder holding info.log and data.log.
    pub dir: PathBuf,
    /// The folder relative to the session root (`head/head`), `.` for the root.
    pub rel: String,
    /// The parsed info.log.
    pub info: InfoLog,
}

impl Port {
    /// Reads `dir/info.log`.
    pub fn open(dir: &Path, rel: String) -> Result<Port> {
        let path = dir.join("info.log");
        let bytes = read(&path)?;
        let info = parse_info_log(&bytes).map_err(|(line, column, problem)| match problem {
            Problem::Missing { .. } => Error::NoType { path: path.clone() },
            problem => Error::Line {
                path: path.clone(),
                line,
                column,
                problem,
            },
        })?;
        Ok(Port {
            dir: dir.to_path_buf(),
            rel,
            info,
        })
    }

    /// The port name recorded in info.log, e.g. `/icubSim/head/state:o`.
    pub fn name(&self) -> Option<&str> {
        self.info.port()
    }

    /// The data.log path.
    pub fn data_path(&self) -> PathBuf {
        self.dir.join("data.log")
    }

    /// Reads and parses data.log (Bottle or frames, as info.log says).
    pub fn read_data(&self, options: &ParseOptions) -> Result<DataLog> {
        let path = self.data_path();
        let io = |error| Error::Io {
            path: path.clone(),
            error,
        };
        let file = std::fs::File::open(&path).map_err(io)?;
        let size = file.metadata().map_err(io)?.len();
        let size = usize::try_from(size).unwrap_or(usize::MAX);
        read_data_log(file, size, self.info.data_type.is_frames(), options).map_err(|e| match e {
            ReadError::Io(error) => Error::Io {
                path: path.clone(),
                error,
            },
            ReadError::Line(e) => Error::Line {
                path: path.clone(),
                line: e.line,
                column: e.column,
                problem: e.problem,
            },
        })
    }

    /// Reads a Bottle port as a numeric stream with its info.log holes.
    /// A port with no complete sample, or a frame port, is an error. The
    /// stamps and values move into the stream (not copied); the returned
    /// log keeps `seq`, the rx stamps and the parse report.
    pub fn read_stream(&self, options: &ParseOptions) -> Result<(NumericStream, DataLog)> {
        let mut log = self.read_data(options)?;
        let Samples::Numbers { width, values } = &mut log.samples else {
            return Err(Error::NotNumeric {
                path: self.dir.join("info.log"),
                data_type: self.info.data_type.to_string(),
            });
        };
        if log.stamp_ns.is_empty() {
            return Err(Error::Empty {
                path: self.data_path(),
                lines: log.report.lines,
            });
        }
        let stream = NumericStream {
            source: self.name().unwrap_or(&self.rel).to_string(),
            stamp_ns: std::mem::take(&mut log.stamp_ns),
            width: *width,
            values: std::mem::take(values),
            holes_ns: self.info.holes_ns(),
        };
        Ok((stream, log))
    }
}

/// Every port folder (a folder holding both info.log and data.log) at any
/// depth under `root`, in path order, with info.log read.
pub fn discover_ports(root: &Path) -> Result<Vec<Port>> {
    let mut ports = Vec::new();
    for entry in walkdir::WalkDir::new(root)
        .follow_links(true)
        .sort_by_file_name()
    {
        let entry = entry.map_err(|e| {
            let path = e.path().unwrap_or(root).to_path_buf();
            let source = e
                .into_io_error()
                .unwrap_or_else(|| std::io::Error::other("filesystem loop"));
            Error::Io {
                path,
                error: source,
            }
        })?;
        let dir = entry.path();
        if !entry.file_type().is_dir() {
            continue;
        }
        let (info, data) = (dir.join("info.log"), dir.join("data.log"));
        let (has_info, has_data) = (
            info.symlink_metadata().is_ok(),
            data.symlink_metadata().is_ok(),
        );
        if !has_info && !has_data {
            continue;
        }
        // Half a port folder, or a log that is not a file, is a broken
        // recording: say so rather than leave the port out unnoticed.
        for (path, present) in [(&info, has_info), (&data, has_data)] {
            if !present || !path.is_file() {
                let why = if present {
                    "is not a regular file"
                } else {
                    "is missing beside its twin log"
                };
                return Err(Error::Io {
                    path: path.clone(),
                    error: std::io::Error::other(format!("a port folder's log {why}")),
                });
            }
        }
        let rel = dir
            .strip_prefix(root)
            .map_or_else(|_| dir.display().to_string(), |r| r.display().to_string());
        let rel = if rel.is_empty() { ".".to_string() } else { rel };
        ports.push(Port::open(dir, rel)?);
    }
    if ports.is_empty() {
        return Err(Error::NoPorts {
            path: root.to_path_buf(),
        });
    }
    Ok(ports)
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })
}
