//! Many fits of p at once, weights frozen: every fit (a sequence, a
//! candidate command, a start) is a column of a block pass (`pass/block.rs`),
//! so a step of all of them is matrix products instead of one
//! matrix-vector pass per fit. Only the slow starts get gradients.
//!
//! The fits are cut into blocks of [`BLOCK_COLS`] in the order given, from
//! their count alone, and the blocks run in parallel on rayon's pool; each
//! fit's result depends on its block's make-up only, never on the threads.

use nalgebra::DMatrix;
use rayon::prelude::*;

use super::fit::Fit;
use crate::error::Result;
use crate::masks::{Masks, SlowStart};
use crate::network::Network;
use crate::pass::{Block, Workspace};
use crate::train::BLOCK_COLS;

/// One fit and the observed frames it explains (`D x T`, model units, the
/// candidate's command in its channels where there is one).
pub(crate) struct FitJob<'a, 'f> {
    pub x: &'a DMatrix<f32>,
    pub fit: &'f mut Fit,
}

/// The fits' slow starts as f32, one `S` vector per column.
fn starts32(points: &[&[f64]]) -> Vec<Vec<f32>> {
    points
        .iter()
        .map(|p| p.iter().map(|&q| q as f32).collect())
        .collect()
}

/// `xs` packed as one block, and a workspace for it.
fn block_of(net: &Network<f32>, xs: &[&DMatrix<f32>]) -> Result<(Block<f32>, Workspace<f32>)> {
    let block = Block::pack(xs)?;
    let ws = net.workspace_block(block.max_len(), block.cols());
    Ok((block, ws))
}

/// One forward pass of `block` from `points`; each column's masked loss.
fn losses(
    net: &Network<f32>,
    ws: &mut Workspace<f32>,
    block: &Block<f32>,
    points: &[&[f64]],
    masks: &Masks,
) -> Result<Vec<f64>> {
    let p32 = starts32(points);
    let starts: Vec<SlowStart<'_, f32>> = p32.iter().map(|p| SlowStart::State(p)).collect();
    net.forward_block(ws, block, &starts, Some(masks), 0.0)?;
    Ok(ws.losses().map(f64::from).collect())
}

/// The masked loss of each `(x, p)`: one forward pass each, as blocks.
pub(crate) fn losses_all(
    net: &Network<f32>,
    points: &[(&DMatrix<f32>, &[f64])],
    masks: &Masks,
) -> Result<Vec<f64>> {
    let per_block: Vec<Vec<f64>> = points
        .par_chunks(BLOCK_COLS)
        .map(|chunk| {
            let xs: Vec<&DMatrix<f32>> = chunk.iter().map(|(x, _)| *x).collect();
            let ps: Vec<&[f64]> = chunk.iter().map(|(_, p)| *p).collect();
            let (block, mut ws) = block_of(net, &xs)?;
            losses(net, &mut ws, &block, &ps, masks)
        })
        .collect::<Result<_>>()?;
    Ok(per_block.into_iter().flatten().collect())
}

/// `iterations` more Adam steps at rate `lr` for every job, then one
/// forward pass at each final point; each keeps the lowest loss it saw.
pub(crate) fn run_all(
    net: &Network<f32>,
    jobs: &mut [FitJob<'_, '_>],
    masks: &Masks,
    iterations: usize,
    lr: f64,
) -> Result<()> {
    run_all_ticking(net, jobs, masks, (iterations, lr), &|_| {})
}

/// [`run_all`], calling `tick(fits x iterations)` as each block finishes.
pub(crate) fn run_all_ticking(
    net: &Network<f32>,
    jobs: &mut [FitJob<'_, '_>],
    masks: &Masks,
    (iterations, lr): (usize, f64),
    tick: &(dyn Fn(usize) + Sync),
) -> Result<()> {
    if iterations == 0 {
        return Ok(());
    }
    jobs.par_chunks_mut(BLOCK_COLS).try_for_each(|chunk| {
        run_block(net, chunk, masks, iterations, lr)?;
        tick(chunk.len() * iterations);
        Ok(())
    })
}

fn run_block(
    net: &Network<f32>,
    jobs: &mut [FitJob<'_, '_>],
    masks: &Masks,
    iterations: usize,
    lr: f64,
) -> Result<()> {
    let xs: Vec<&DMatrix<f32>> = jobs.iter().map(|j| j.x).collect();
    let (block, mut ws) = block_of(net, &xs)?;
    for round in 0..=iterations {
        let points: Vec<Vec<f64>> = jobs.iter().map(|j| j.fit.point().to_vec()).collect();
        let refs: Vec<&[f64]> = points.iter().map(|p| &p[..]).collect();
        let ls = losses(net, &mut ws, &block, &refs, masks)?;
        for (job, l) in jobs.iter_mut().zip(ls) {
            job.fit.observe(l);
        }
        if round == iterations {
            break;
        }
        net.backward_block(&mut ws, &block, None)?;
        for (j, job) in jobs.iter_mut().enumerate() {
            job.fit.step(ws.slow_start_grad_of(j), lr);
        }
    }
    Ok(())
}
