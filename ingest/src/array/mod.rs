//! Plain numeric arrays, as other labs' robot datasets ship them: numeric
//! text (`numpy.savetxt`, CSV), NumPy `.npy` files, and `.npz` archives of
//! them. Arrays carry no clock: the dataset's layout gives the rate.
//!
//! The parsers work on bytes ([`parse_text`], [`parse_npy`], [`parse_npz`]);
//! [`read_text`], [`read_npy`] and [`read_npz`] open the file and put its
//! path (and, for text, the line and column) into every error.
//!
//! ```
//! use mtdata_ingest::array::{parse_text, TextOptions};
//!
//! let text = b"# joints\n1.0e+00 2.0e+00\n3.0e+00 4.0e+00\n";
//! let a = parse_text(text, &TextOptions::default())?;
//! assert_eq!((a.rows, a.cols), (2, 2));
//! assert_eq!(a.values, [1.0, 2.0, 3.0, 4.0]);
//! # Ok::<(), mtdata_ingest::array::TextError>(())
//! ```

mod npy;
mod npz;
mod text;

use std::path::Path;

pub use npy::parse_npy;
pub use npz::parse_npz;
pub use text::{Delimiter, TextArray, TextError, TextOptions, parse_text};

use crate::error::{Error, Result};

/// An N-dimensional array in C order.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Its dimensions, outermost first.
    pub shape: Vec<usize>,
    /// Its values.
    pub values: Values,
}

/// An array's values: numbers as `f64`, or `uint8` bytes as stored (image
/// stacks, which would take eight times the memory as floats).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Floats, integers and booleans, as `f64`.
    F64(Vec<f64>),
    /// `uint8` values.
    U8(Vec<u8>),
}

impl Values {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::U8(v) => v.len(),
        }
    }

    /// No values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values as `f64` (bytes converted), without a copy when they are already.
    pub fn into_f64(self) -> Vec<f64> {
        match self {
            Values::F64(v) => v,
            Values::U8(v) => v.into_iter().map(f64::from).collect(),
        }
    }

    /// The values as `f64` (bytes converted).
    pub fn to_f64(&self) -> Vec<f64> {
        match self {
            Values::F64(v) => v.clone(),
            Values::U8(v) => v.iter().map(|&b| f64::from(b)).collect(),
        }
    }

    /// Values stored in Fortran order (first index fastest) for `shape`,
    /// laid out in C order (last index fastest).
    pub(crate) fn to_c_order(&self, shape: &[usize]) -> Values {
        fn permute<T: Copy>(v: &[T], shape: &[usize]) -> Vec<T> {
            let n = shape.len();
            // Fortran strides: the first axis is contiguous.
            let mut strides = vec![1usize; n];
            for k in 1..n {
                strides[k] = strides[k - 1] * shape[k - 1];
            }
            let mut out = Vec::with_capacity(v.len());
            let mut index = vec![0usize; n];
            for _ in 0..v.len() {
                let at: usize = index.iter().zip(&strides).map(|(i, s)| i * s).sum();
                out.push(v[at]);
                // Next C-order index: the last axis counts fastest.
                for k in (0..n).rev() {
                    index[k] += 1;
                    if index[k] < shape[k] {
                        break;
                    }
                    index[k] = 0;
                }
            }
            out
        }
        match self {
            Values::F64(v) => Values::F64(permute(v, shape)),
            Values::U8(v) => Values::U8(permute(v, shape)),
        }
    }
}

fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })
}

/// Reads a numeric text file ([`parse_text`]); errors name the file, line and column.
pub fn read_text(path: &Path, options: &TextOptions) -> Result<TextArray> {
    let bytes = read_file(path)?;
    parse_text(&bytes, options).map_err(|e| Error::Line {
        path: path.to_path_buf(),
        line: e.line,
        column: e.column,
        problem: e.problem,
    })
}

/// Reads a `.npy` file ([`parse_npy`]).
pub fn read_npy(path: &Path) -> Result<Array> {
    let bytes = read_file(path)?;
    parse_npy(&bytes).map_err(|problem| Error::Array {
        path: path.to_path_buf(),
        problem,
    })
}

/// Reads a `.npz` archive ([`parse_npz`]): its arrays by name, in archive order.
pub fn read_npz(path: &Path) -> Result<Vec<(String, Array)>> {
    let bytes = read_file(path)?;
    parse_npz(&bytes).map_err(|problem| Error::Array {
        path: path.to_path_buf(),
        problem,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn fortran_to_c_order_in_three_dimensions() {
        // shape (2, 3, 2); C-order value = 100 i + 10 j + k.
        let shape = [2, 3, 2];
        let mut fortran = Vec::new();
        for k in 0..2 {
            for j in 0..3 {
                for i in 0..2 {
                    fortran.push(f64::from(100 * i + 10 * j + k));
                }
            }
        }
        let Values::F64(c) = Values::F64(fortran).to_c_order(&shape) else {
            unreachable!()
        };
        let want: Vec<f64> = (0..2)
            .flat_map(|i| {
                (0..3).flat_map(move |j| (0..2).map(move |k| f64::from(100 * i + 10 * j + k)))
            })
            .collect();
        assert_eq!(c, want);
    }
}
