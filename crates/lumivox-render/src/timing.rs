//! GPU time per pass, from timestamp queries.
//!
//! The frame's single-pass phases (ray casting, deferred shading, display) write
//! timestamps at the beginning and end of their own compute pass; the difference
//! is that pass's GPU time. An empty pass at the frame's start writes one more, and
//! the time from it to the first timed pass is the preparation: brick
//! classification and light-cache builds, which span many passes. (Timestamps in
//! empty marker passes between phases were tried first: on lavapipe a marker's
//! timestamp landed after the next dispatch, so the ray pass's time showed under
//! the phase before it. Timestamps on the dispatching pass itself are right.)
//! Phases a frame skips (no classification when the TF is unchanged, no cache
//! rebuild for a static light) show as what they are: almost zero.

use crate::readback::read_buffer;
use crate::{GpuContext, RenderError};

/// Queries a frame can hold: a start and two per timed pass.
const CAPACITY: u32 = 16;

/// What happens between the frame's start and its first timed pass: brick
/// classification and the light caches, when they are rebuilt.
const PREPARATION: &str = "bricks + light caches";

/// The GPU time one phase of the last timed frame took.
#[derive(Debug, Clone, PartialEq)]
pub struct PassTime {
    pub pass: &'static str,
    pub ms: f64,
}

#[derive(Debug)]
pub(crate) struct FrameTimer {
    queries: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    labels: Vec<&'static str>,
    /// Nanoseconds per timestamp tick.
    period_ns: f32,
}

impl FrameTimer {
    pub(crate) fn new(ctx: &GpuContext) -> Result<Self, RenderError> {
        if !ctx
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return Err(RenderError::Unsupported(
                "GPU pass timing needs timestamp queries (TIMESTAMP_QUERY), which this \
                 adapter or device lacks; time whole frames on the CPU instead"
                    .into(),
            ));
        }
        let queries = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("lumivox pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: CAPACITY,
        });
        let resolved = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lumivox resolved timestamps"),
            size: u64::from(CAPACITY) * 8,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Ok(Self {
            queries,
            resolved,
            labels: Vec::new(),
            period_ns: ctx.queue.get_timestamp_period(),
        })
    }

    /// Starts a frame: its first mark is the start time.
    pub(crate) fn begin(&mut self, encoder: &mut wgpu::CommandEncoder) {
        self.labels.clear();
        drop(encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("lumivox frame start"),
            timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                query_set: &self.queries,
                beginning_of_pass_write_index: None,
                end_of_pass_write_index: Some(0),
            }),
        }));
        self.labels.push(PREPARATION);
    }

    /// Timestamps for the beginning and end of the pass `label`; `None` once the
    /// frame's queries are used up.
    pub(crate) fn pass(
        &mut self,
        label: &'static str,
    ) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        if self.labels.is_empty() {
            return None;
        }
        let begin = 1 + 2 * (self.labels.len() as u32 - 1);
        if begin + 1 >= CAPACITY {
            return None;
        }
        self.labels.push(label);
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(begin),
            end_of_pass_write_index: Some(begin + 1),
        })
    }

    /// Resolves the frame's marks into the readable buffer.
    pub(crate) fn finish(&self, encoder: &mut wgpu::CommandEncoder) {
        let n = self.query_count();
        if n > 0 {
            encoder.resolve_query_set(&self.queries, 0..n, &self.resolved, 0);
        }
    }

    fn query_count(&self) -> u32 {
        match self.labels.len() as u32 {
            0 => 0,
            n => 1 + 2 * (n - 1),
        }
    }

    /// The phases of the last frame, in order (blocks until it has finished): the
    /// preparation before the first timed pass, then each timed pass.
    pub(crate) fn read(&self, ctx: &GpuContext) -> Result<Vec<PassTime>, RenderError> {
        if self.labels.len() < 2 {
            return Ok(Vec::new());
        }
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&read_buffer(ctx, &self.resolved)?);
        let ms = |a: u64, b: u64| b.saturating_sub(a) as f64 * f64::from(self.period_ns) * 1e-6;
        let mut times = vec![PassTime {
            pass: PREPARATION,
            ms: ms(ticks[0], ticks[1]),
        }];
        for (k, &pass) in self.labels.iter().enumerate().skip(1) {
            let begin = 1 + 2 * (k - 1);
            times.push(PassTime {
                pass,
                ms: ms(ticks[begin], ticks[begin + 1]),
            });
        }
        Ok(times)
    }
}
