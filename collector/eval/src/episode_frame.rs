//! A picture of one moment of an episode, for people: what the robot sees, its goal mask,
//! its LiDAR scan and the map with the path so far, with the step's numbers written below.

use sacnav_shared::GOAL_CLASSES;
use sacnav_sim::Observation;
use sacnav_sim::home::{Canvas, EpisodePath, Floor, FloorMap};

use crate::episode_run::EpisodeRun;
use crate::view_camera::ViewImages;

/// Background of the frame.
const BACKGROUND: [u8; 3] = [28, 28, 32];
/// Colour of the panel titles and the numbers.
const INK: [u8; 3] = [230, 230, 230];
/// Pixels between panels and around them.
const GAP: usize = 6;
/// Height of the strip above the panels that names them.
const TITLE: usize = 12;
/// Height of the strip of numbers below the panels.
const NUMBERS: usize = 34;
/// Colour of the goal's pixels in the mask panel.
const GOAL: [u8; 3] = [230, 0, 230];
/// Metres from the robot to the edge of the LiDAR panel (rooms are a few metres across).
const LIDAR_PLOT_RANGE: f32 = 4.0;
/// Colour of the robot on the map and in the LiDAR panel.
const ROBOT: [u8; 3] = [255, 140, 0];

/// Draws the frames of one episode: its floor map is drawn once, each frame pastes the views
/// and draws the scan, path and numbers of that moment.
#[derive(Debug, Clone)]
pub struct EpisodeFrame {
    floor: Floor,
    map: FloorMap,
    view: (usize, usize),
    lidar_range: f32,
    horizon: usize,
    size: (usize, usize),
}

impl EpisodeFrame {
    /// The frames of an episode on `floor` of home `home`, with views of `view` (width,
    /// height) pixels, LiDAR plotted out to `lidar_range` metres and the path coloured over
    /// `horizon` steps (the step limit).
    pub fn new(
        floor: &Floor,
        home: u64,
        view: (usize, usize),
        lidar_range: f32,
        horizon: usize,
    ) -> Self {
        let side = view.1.max(16);
        let map = FloorMap::fitted(floor, home, side * 3 / 2, side);
        let width = GAP * 5 + view.0 * 2 + side + map.canvas().width();
        let height = GAP * 2 + TITLE + side.max(map.canvas().height()) + NUMBERS;
        Self {
            floor: floor.clone(),
            map,
            view,
            lidar_range: lidar_range.max(0.1),
            horizon,
            size: (width, height),
        }
    }

    /// Frame width and height, pixels.
    pub fn size(&self) -> (usize, usize) {
        self.size
    }

    /// The frame of `run` now: `images` as the robot sees them (grey when `None`), the
    /// observation's scan and pose, the path so far, and the step's numbers; `outcome` is
    /// written at the right end of the numbers (empty while the episode runs).
    pub fn draw(
        &self,
        images: Option<ViewImages<'_>>,
        obs: Option<&Observation>,
        run: &EpisodeRun,
        outcome: &str,
    ) -> Canvas {
        let (w, h) = self.size;
        let mut c = Canvas::new(w, h, BACKGROUND);
        let (vw, vh) = self.view;
        let side = vh.max(16);
        let top = (GAP + TITLE) as isize;
        let xs = [GAP, GAP * 2 + vw, GAP * 3 + vw * 2, GAP * 4 + vw * 2 + side];
        for (x, title) in xs.iter().zip(["camera", "goal mask", "lidar", "map"]) {
            c.text_at(*x as isize, GAP as isize, title, 1, INK);
        }
        match images {
            Some(v) if v.width == vw && v.height == vh => {
                c.paste_rgb(vw, vh, v.rgb, xs[0] as isize, top);
                let mask: Vec<u8> = v
                    .mask
                    .iter()
                    .flat_map(|&m| if m != 0 { GOAL } else { [0; 3] })
                    .collect();
                c.paste_rgb(vw, vh, &mask, xs[1] as isize, top);
            }
            _ => {
                for x in &xs[..2] {
                    let x = *x as isize;
                    c.fill(x, top, x + vw as isize - 1, top + vh as isize - 1, [90; 3]);
                }
            }
        }
        self.draw_lidar(&mut c, obs, xs[2] as isize, top, side);
        self.draw_map(&mut c, obs, run, xs[3] as isize, top);
        self.draw_numbers(&mut c, run, outcome, top + side.max(self.map_h()) as isize);
        c
    }

    fn map_h(&self) -> usize {
        self.map.canvas().height()
    }

    /// The scan seen from above, the robot in the middle facing up, rings every metre, out to
    /// [`LIDAR_PLOT_RANGE`] (farther hits drawn dim at the edge, in their direction).
    fn draw_lidar(
        &self,
        c: &mut Canvas,
        obs: Option<&Observation>,
        x0: isize,
        y0: isize,
        side: usize,
    ) {
        let s = side as isize;
        c.fill(x0, y0, x0 + s - 1, y0 + s - 1, [0; 3]);
        let (cx, cy) = (x0 + s / 2, y0 + s / 2);
        let range = self.lidar_range.min(LIDAR_PLOT_RANGE);
        let scale = (side as f32 / 2.0 - 3.0) / range;
        for r in 1..=range.floor() as usize {
            let radius = r as f32 * scale;
            for k in 0..(8.0 * radius) as usize {
                let a = k as f32 / (8.0 * radius) * std::f32::consts::TAU;
                c.put(
                    cx + (radius * a.cos()).round() as isize,
                    cy + (radius * a.sin()).round() as isize,
                    [60; 3],
                );
            }
        }
        if let Some(obs) = obs {
            for p in &obs.lidar {
                let d = (p[0] * p[0] + p[1] * p[1]).sqrt();
                let (shown, col) = match d > range {
                    true => (range / d, [40, 110, 40]),
                    false => (1.0, [80, 255, 80]),
                };
                // Agent frame: x forward (up the panel), y to the left.
                let x = cx - (p[1] * shown * scale).round() as isize;
                let y = cy - (p[0] * shown * scale).round() as isize;
                c.fill(x, y, x + 1, y + 1, col);
            }
        }
        c.fill(cx - 2, cy - 2, cx + 2, cy + 2, ROBOT);
        c.line((cx, cy), (cx, cy - 8), 1, ROBOT);
    }

    /// The floor with the goal outlined, the path so far and the robot with its heading.
    fn draw_map(
        &self,
        c: &mut Canvas,
        obs: Option<&Observation>,
        run: &EpisodeRun,
        x0: isize,
        y0: isize,
    ) {
        let mut map = self.map.clone();
        let to_px = map.to_px();
        let drawn = EpisodePath {
            goal_class: run.start_info().goal_class,
            path: run.path(),
            collided: run.collided(),
            success: run.success(),
            steps: run.steps(),
        };
        drawn.draw(&self.floor, map.canvas_mut(), &to_px, self.horizon, 1);
        if let Some(obs) = obs {
            let p = obs.pose;
            let (x, y) = to_px([p.x, p.y]);
            let tip = to_px([p.x + 0.5 * p.yaw.cos(), p.y + 0.5 * p.yaw.sin()]);
            map.canvas_mut().line((x, y), tip, 2, ROBOT);
            map.canvas_mut().fill(x - 2, y - 2, x + 2, y + 2, ROBOT);
        }
        c.paste(map.canvas(), x0, y0);
    }

    /// Home, goal, step, the last reward, the return, the distance left and the collisions.
    fn draw_numbers(&self, c: &mut Canvas, run: &EpisodeRun, outcome: &str, y0: isize) {
        let start = run.start_info();
        let goal = GOAL_CLASSES
            .get(start.goal_class as usize)
            .copied()
            .unwrap_or("?");
        let distance = run.last().map_or(start.start_distance, |i| i.distance);
        let reward = run.last().map_or(0.0, |i| i.reward);
        let first = format!(
            "home {} floor {}   goal {goal}   step {}/{}",
            start.home,
            start.floor,
            run.steps(),
            self.horizon
        );
        let second = format!(
            "reward {reward:+.3}   return {:+.2}   {distance:.1} m to go   {} collisions",
            run.episode_return(),
            run.collisions()
        );
        let x = GAP as isize;
        c.text_at(x, y0 + GAP as isize, &first, 2, INK);
        c.text_at(x, y0 + GAP as isize + 14, &second, 2, INK);
        if !outcome.is_empty() {
            let col = if run.success() {
                [80, 230, 80]
            } else {
                [255, 90, 90]
            };
            let right = self.size.0 as isize - GAP as isize - Canvas::text_width(outcome, 3);
            c.text_at(right, y0 + GAP as isize + 2, outcome, 3, col);
        }
    }
}
