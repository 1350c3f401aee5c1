//! SPRING in the matcher ([`Metric::Spring`]): one streaming subsequence DTW step per template
//! and frame over the template's raw frames ([`crate::spring`]), and the event of a reported
//! subsequence.
//!
//! The hop, the budget and the window features do not apply. Nothing allocates or panics: a bad
//! frame distance is [`StreamError::Spring`].

use crate::dtw::FrameMetric;
use crate::error::StreamError;
use crate::motion::Instant;

use super::event::Event;
use super::state::Matcher;
use super::templates::Templates;

impl<
        't,
        T: Templates,
        const J: usize,
        const W: usize,
        const P: usize,
        const K: usize,
        const R: usize,
        const M: usize,
    > Matcher<'t, T, J, W, P, K, R, M>
{
    /// One SPRING step of template `k` on the current frame.
    pub(super) fn spring_step(
        &mut self,
        k: usize,
        frame: u64,
        time: Instant,
    ) -> Result<Option<Event<'t>>, StreamError> {
        let templates = self.templates;
        let n = self.joints;
        let metric = FrameMetric::new(&self.weights[..n], &self.kinds[..n]);
        let (cur, buf) = (&self.frame, &mut self.tpl_frame);
        let step = self.springs[k].step(|i| {
            for (j, b) in buf[..n].iter_mut().enumerate() {
                match templates.spring_sample(k, i, j) {
                    Some(y) => *b = y,
                    None => return f32::NAN,
                }
            }
            metric.frame_distance(&cur[..n], &buf[..n])
        });
        let Some(m) = step.map_err(StreamError::Spring)? else {
            return Ok(None);
        };
        if frame < self.tracks[k].quiet_until {
            return Ok(None);
        }
        if let Some(r) = self.cfg.refractory {
            self.tracks[k].quiet_until = frame + u64::from(r) + 1;
        }
        Ok(Some(self.spring_event(k, m, time)))
    }

    pub(super) fn spring_event(
        &mut self,
        k: usize,
        m: crate::spring::SpringMatch,
        time: Instant,
    ) -> Event<'t> {
        let templates = self.templates;
        let th = templates.spring_threshold(k);
        self.stats.events += 1;
        Event {
            template: k,
            label: templates.label(k),
            distance: m.distance,
            ratio: if th > 0.0 { m.distance / th } else { 0.0 },
            scale: (m.end - m.start + 1) as f32 / templates.spring_frames(k).max(1) as f32,
            window_start: self.time_of(m.start),
            window_end: self.time_of(m.end),
            decided_at: time,
        }
    }
}
