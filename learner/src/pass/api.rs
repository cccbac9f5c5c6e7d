//! The passes as [`Network`] methods: the buffers they reuse
//! ([`Workspace`]), the checks on their inputs, and the forward and
//! backward passes under uniform mixing or per-channel [`Masks`].

use nalgebra::DMatrix;

use super::workspace::Workspace;
use crate::error::{Error, Result};
use crate::float::Float;
use crate::masks::{Masks, SlowStart};
use crate::network::Network;
use crate::team::Team;

impl<T: Float> Network<T> {
    /// Buffers for sequences of up to `max_steps` steps.
    pub fn workspace(&self, max_steps: usize) -> Workspace<T> {
        Workspace::new(self.spec().kind, self.spec().sizes, max_steps)
    }

    /// Buffers for sequences of up to `max_steps` steps whose passes split
    /// the fast rows over `threads` threads of a team of its own, made here
    /// once ([`Workspace::with_team`]). When the threads cannot be made, the
    /// passes run on the caller's thread ([`Workspace::threads`] tells).
    pub fn workspace_threads(&self, max_steps: usize, threads: usize) -> Workspace<T> {
        let team = Team::new(threads).unwrap_or_else(|_| Team::solo());
        self.workspace_team(max_steps, &team)
    }

    /// Buffers whose passes split the fast rows over the workers of `team`.
    pub fn workspace_team(&self, max_steps: usize, team: &Team) -> Workspace<T> {
        Workspace::new(self.spec().kind, self.spec().sizes, max_steps).with_team(
            self.spec().kind,
            self.spec().sizes,
            team,
        )
    }

    fn check_input(&self, ws: &Workspace<T>, x: &DMatrix<T>, row: Option<usize>) -> Result<()> {
        let s = self.spec().sizes;
        if ws.max_cols != 1 {
            return Err(Error::Mismatch {
                what: "workspace columns (one sequence; blocks use forward_block)",
                model: "1".into(),
                data: ws.max_cols.to_string(),
            });
        }
        if x.nrows() != s.input {
            return Err(Error::Mismatch {
                what: "channels",
                model: s.input.to_string(),
                data: x.nrows().to_string(),
            });
        }
        if x.ncols() < 2 || x.ncols() > ws.max_steps + 1 {
            return Err(Error::Mismatch {
                what: "sequence length (steps; workspace limit)",
                model: format!("2..={}", ws.max_steps + 1),
                data: x.ncols().to_string(),
            });
        }
        if let Some(r) = row
            && r >= s.sequences
        {
            return Err(Error::Mismatch {
                what: "slow_init row",
                model: format!("{} rows", s.sequences),
                data: r.to_string(),
            });
        }
        Ok(())
    }

    /// Forward pass over `x` (`D x T`, model units, one column per step) from
    /// `slow_init` row `row` (`None`: p = 0) at mixing ratio `alpha`. Returns
    /// the loss (MSE over steps 1..T-1); the states stay in `ws` for
    /// [`Self::backward`] and [`Workspace::prediction`].
    pub fn forward(
        &self,
        ws: &mut Workspace<T>,
        x: &DMatrix<T>,
        row: Option<usize>,
        alpha: T,
    ) -> Result<T> {
        self.check_input(ws, x, row)?;
        let start = row.map_or(SlowStart::Zero, SlowStart::Row);
        self.gather_slow_init_col(ws, 0, start);
        ws.set_uniform(alpha);
        Ok(self.run_forward(ws, x))
    }

    /// Forward pass with per-channel feedback and loss ([`Masks`]) from any
    /// slow start. The loss is the MSE over the channels in the loss only.
    pub fn forward_masked(
        &self,
        ws: &mut Workspace<T>,
        x: &DMatrix<T>,
        start: SlowStart<'_, T>,
        masks: &Masks,
    ) -> Result<T> {
        let row = match start {
            SlowStart::Row(r) => Some(r),
            _ => None,
        };
        self.check_input(ws, x, row)?;
        masks.check(self.spec().sizes.input)?;
        if let SlowStart::State(p) = start
            && p.len() != self.spec().sizes.slow
        {
            return Err(Error::Mismatch {
                what: "slow state length",
                model: self.spec().sizes.slow.to_string(),
                data: p.len().to_string(),
            });
        }
        self.gather_slow_init_col(ws, 0, start);
        ws.set_masks(masks);
        Ok(self.run_forward(ws, x))
    }

    fn run_forward(&self, ws: &mut Workspace<T>, x: &DMatrix<T>) -> T {
        let n = x.ncols() - 1;
        ws.steps = n;
        ws.col_steps[0] = n;
        // The weights with a row per fast unit, in aligned columns, with
        // W_yf (D x F) and the slow layer's from_fast (S x F) transposed:
        // their rows are too few for the matrix-vector tiles, so both passes
        // take dot products of length F instead (measured at Case 2: the
        // D x F and S x F products had cost as much as the fast layer's
        // share of a thread). The backward pass reuses the copy.
        ws.weights.refresh(self);
        crate::pass::forward(self, ws, x.as_slice(), n);
        ws.losses().next().unwrap_or_else(T::zero)
    }

    /// Backward pass after [`Self::forward`] with the same `x`, `row` and
    /// `alpha`: adds the loss gradient to `grad` (layout order). The
    /// `slow_init` row gets its gradient only when `learn_slow_init`.
    pub fn backward(
        &self,
        ws: &mut Workspace<T>,
        x: &DMatrix<T>,
        row: Option<usize>,
        alpha: T,
        learn_slow_init: bool,
        grad: &mut [T],
    ) -> Result<()> {
        self.check_input(ws, x, row)?;
        debug_assert!(ws.alpha_early.iter().all(|&a| a == alpha));
        self.backward_masked(ws, x, Some(&mut *grad))?;
        if let (true, Some(r)) = (learn_slow_init, row) {
            let si = &self.layout().tensors[self.layout().tensors.len() - 1];
            let rows = si.rows;
            for (k, &g) in ws.dp.iter().enumerate() {
                grad[si.offset + k * rows + r] += g;
            }
        }
        Ok(())
    }

    /// Backward pass after [`Self::forward_masked`] (or [`Self::forward`])
    /// with the same `x`, under the masks of that pass. Adds the weight
    /// gradient to `grad` when given (the `slow_init` tensor is left alone);
    /// the gradient with respect to the slow start p is always computed and
    /// read with [`Workspace::slow_start_grad`]. Recognition passes `None`:
    /// weights frozen, only p is fitted, and the weight GEMMs are skipped.
    pub fn backward_masked(
        &self,
        ws: &mut Workspace<T>,
        x: &DMatrix<T>,
        grad: Option<&mut [T]>,
    ) -> Result<()> {
        self.check_input(ws, x, None)?;
        let glen = grad.as_ref().map_or(self.layout().len, |g| g.len());
        if glen != self.layout().len || ws.steps + 1 != x.ncols() {
            return Err(Error::Mismatch {
                what: "gradient length / steps of the last forward pass",
                model: format!("{} / {}", self.layout().len, ws.steps + 1),
                data: format!("{} / {}", glen, x.ncols()),
            });
        }
        let n = ws.steps;
        crate::pass::backward(self, ws, x.as_slice(), n, grad);
        Ok(())
    }

    /// Copies the slow start (a `slow_init` row, column-major `sequences x S`,
    /// a given state, or 0) into `ws.p`, or into column `j` of a block's.
    pub(crate) fn gather_slow_init_col(
        &self,
        ws: &mut Workspace<T>,
        j: usize,
        start: SlowStart<'_, T>,
    ) {
        let s = self.spec().sizes.slow;
        for (k, p) in ws.p[j * s..(j + 1) * s].iter_mut().enumerate() {
            *p = match start {
                SlowStart::Row(r) => self.slow_init_at(r, k),
                SlowStart::State(v) => v.get(k).copied().unwrap_or_else(T::zero),
                SlowStart::Zero => T::zero(),
            };
        }
    }
}
