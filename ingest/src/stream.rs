//! The stream type every reader produces and the aligner consumes.

/// One timestamped numeric stream of a recording: a port of a yarp
/// session, or a topic of a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericStream {
    /// Where it came from: the port name (`/icubSim/head/state:o`) or topic.
    pub source: String,
    /// Sample times, unix ns, strictly increasing.
    pub stamp_ns: Vec<i64>,
    /// Values per sample.
    pub width: usize,
    /// Row-major, `stamp_ns.len() * width` values.
    pub values: Vec<f64>,
    /// Known holes (disconnected..reconnected), unix ns; never interpolated across.
    pub holes_ns: Vec<(i64, i64)>,
}

impl NumericStream {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.stamp_ns.len()
    }

    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.stamp_ns.is_empty()
    }

    /// Sample `i`'s values, if there is one.
    pub fn row(&self, i: usize) -> Option<&[f64]> {
        self.values.get(i * self.width..(i + 1) * self.width)
    }

    /// Keeps only the first `width` values of each sample.
    pub fn truncate_width(&mut self, width: usize) {
        if width >= self.width {
            return;
        }
        let old = self.width;
        let mut values = Vec::with_capacity(self.len() * width);
        for row in self.values.chunks_exact(old) {
            values.extend_from_slice(&row[..width]);
        }
        self.values = values;
        self.width = width;
    }
}
