//! The steps an acting LSTM reads when it runs over a window of each episode's last steps.

use std::collections::VecDeque;

/// Per lane, the embeddings of its episode's last `len` steps and how many steps it has run.
#[derive(Debug, Clone)]
pub(crate) struct ActWindow {
    len: usize,
    lanes: Vec<VecDeque<Vec<f32>>>,
    steps: Vec<usize>,
}

impl ActWindow {
    /// Windows of `len` (at least 1) steps for `lanes` lanes, all empty.
    pub(crate) fn new(len: usize, lanes: usize) -> Self {
        Self {
            len: len.max(1),
            lanes: vec![VecDeque::new(); lanes],
            steps: vec![0; lanes],
        }
    }

    /// Steps in a full window.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Empties lane `lane`'s window (its episode starts again); out-of-range lanes are ignored.
    pub(crate) fn reset_lane(&mut self, lane: usize) {
        if let (Some(w), Some(s)) = (self.lanes.get_mut(lane), self.steps.get_mut(lane)) {
            w.clear();
            *s = 0;
        }
    }

    /// Empties every window.
    pub(crate) fn reset(&mut self) {
        for lane in 0..self.lanes.len() {
            self.reset_lane(lane);
        }
    }

    /// Adds this step's embedding of every lane (`e`: one row of `width` values per lane,
    /// row-major) and gives the lanes whose episode is now longer than the window: only for
    /// them does the window differ from the LSTM state carried from the episode's start.
    pub(crate) fn push(&mut self, e: &[f32], width: usize) -> Vec<usize> {
        let mut long = Vec::new();
        for (lane, (w, row)) in self.lanes.iter_mut().zip(e.chunks_exact(width)).enumerate() {
            if w.len() == self.len {
                w.pop_front();
            }
            w.push_back(row.to_vec());
            self.steps[lane] += 1;
            if self.steps[lane] > self.len {
                long.push(lane);
            }
        }
        long
    }

    /// The full windows of `lanes`, oldest step first: `[lanes.len(), len, width]` row-major.
    pub(crate) fn windows(&self, lanes: &[usize]) -> Vec<f32> {
        lanes
            .iter()
            .filter_map(|&l| self.lanes.get(l))
            .flat_map(|w| w.iter().flatten().copied())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_each_lanes_last_steps_and_says_which_outgrew_it() {
        let mut w = ActWindow::new(2, 2);
        // Step 1 and 2: both lanes within the window.
        assert!(w.push(&[1.0, 1.5, 10.0, 10.5], 2).is_empty());
        assert!(w.push(&[2.0, 2.5, 20.0, 20.5], 2).is_empty());
        // Step 3: both longer than the window; the oldest step is gone.
        assert_eq!(w.push(&[3.0, 3.5, 30.0, 30.5], 2), vec![0, 1]);
        assert_eq!(w.windows(&[1]), vec![20.0, 20.5, 30.0, 30.5]);
        assert_eq!(
            w.windows(&[0, 1]),
            vec![2.0, 2.5, 3.0, 3.5, 20.0, 20.5, 30.0, 30.5]
        );
        // Lane 0 starts a new episode: inside its window again.
        w.reset_lane(0);
        w.reset_lane(7);
        assert_eq!(w.push(&[4.0, 4.5, 40.0, 40.5], 2), vec![1]);
        assert_eq!(w.windows(&[0]), vec![4.0, 4.5]);
        w.reset();
        assert!(w.push(&[5.0, 5.5, 50.0, 50.5], 2).is_empty());
        assert_eq!(w.len(), 2);
    }
}
