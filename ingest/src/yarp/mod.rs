//! iCub `yarpdatadumper` recordings: one folder per port with `info.log`
//! and `data.log` (format: the shared FORMATS.md).

pub mod data;
pub mod info;
pub mod number;
pub mod port;

pub use data::{
    DataLog, LineError, ParseOptions, ParseReport, ReadError, Samples, parse_data_log,
    read_data_log,
};
pub use info::{ConnectionEvent, DataType, InfoLog, parse_info_log};
pub use port::{Port, discover_ports};
