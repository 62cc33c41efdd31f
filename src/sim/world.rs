//! The arena the simulated robot drives in: a walled hall, box obstacles and round pillars,
//! ray casting against them for the laser, and the rough floor patches of uneven terrain.
//!
//! Coordinates are the odometry frame (`odom`), metres, with the hall's south-west corner at the
//! origin; the robot drives east along a lane between the south wall and a row of boxes.

use rand::seq::SliceRandom as _;
use rand_chacha::ChaCha8Rng;

/// How much smaller the TurtleBot's world is than the Husky's: every distance of the hall,
/// the lane's clearances, the floor cells and the planner's slow-down distances (the world owns
/// the number; `platform` scales the TurtleBot's planner by it). 0.4 puts the lane 0.5 m from
/// the wall and the boxes (the Husky's 1.25 m), well inside the LDS's 3.5 m, and the goal 7.8 m
/// from the start.
pub const TURTLEBOT_SCALE: f64 = 0.4;

/// An axis-aligned box obstacle (a crate, a cabinet), metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// South-west corner (x, y), metres.
    pub min_m: [f64; 2],
    /// North-east corner (x, y), metres.
    pub max_m: [f64; 2],
}

/// A round pillar or barrel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pillar {
    /// Centre (x, y), metres.
    pub centre_m: [f64; 2],
    /// Radius, metres.
    pub radius_m: f64,
}

/// The walled hall with its obstacles.
#[derive(Debug, Clone, PartialEq)]
pub struct Arena {
    /// Extent along x (west to east), metres.
    pub width_m: f64,
    /// Extent along y (south to north), metres.
    pub depth_m: f64,
    /// Box obstacles.
    pub blocks: Vec<Block>,
    /// Round obstacles.
    pub pillars: Vec<Pillar>,
    /// Where the robot starts, facing east (x, y), metres.
    pub start_m: [f64; 2],
    /// Where the goal is (x, y), metres.
    pub goal_m: [f64; 2],
    /// Side of a floor cell of uneven terrain ([`Terrain`]), metres.
    pub floor_cell_m: f64,
}

impl Arena {
    /// The hall every scenario uses: 24 m × 8 m, the robot's lane 1.25 m from the south wall
    /// and 1.25 m from a row of boxes, 19.5 m from start to goal (about 40 s at 0.5 m/s).
    ///
    /// The layout is chosen for the laser noise vital (§III-E), which draws the scan into a
    /// 15 m × 15 m image at 40 px/m: walls parallel to the lane and close to it are drawn as
    /// unbroken straight lines, which Immerkær's mask cancels, so a clean scan scores low and
    /// range noise (which breaks the lines up) scores high. The north wall and the pillars are
    /// far enough that most of their returns fall outside the image.
    pub fn hall() -> Self {
        let lane_y = 1.25;
        let blocks = [4.0, 8.0, 12.0, 16.0]
            .iter()
            .map(|&x| Block { min_m: [x, 2.5], max_m: [x + 1.2, 3.5] })
            .collect();
        let pillars = vec![
            Pillar { centre_m: [6.0, 6.0], radius_m: 0.3 },
            Pillar { centre_m: [14.0, 5.5], radius_m: 0.3 },
            Pillar { centre_m: [19.0, 6.5], radius_m: 0.4 },
        ];
        Self {
            width_m: 24.0,
            depth_m: 8.0,
            blocks,
            pillars,
            start_m: [1.5, lane_y],
            goal_m: [21.0, lane_y],
            floor_cell_m: Terrain::CELL_M,
        }
    }

    /// The TurtleBot's hall: [`Arena::hall`] with every distance scaled by
    /// [`TURTLEBOT_SCALE`]: 9.6 m × 3.2 m, the lane 0.5 m from
    /// the south wall and the boxes, the north wall 2.7 m from it (inside the LDS-01's 3.5 m),
    /// 7.8 m from start to goal, floor cells of 0.8 m. At 0.4 × the Husky's speed a run takes the
    /// Husky's time, and the laser sees its hall at its own scale as the Husky sees its own.
    pub fn small_hall() -> Self {
        Self::hall().scaled(TURTLEBOT_SCALE)
    }

    /// This arena with every distance multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        let p = |v: [f64; 2]| [v[0] * factor, v[1] * factor];
        Self {
            width_m: self.width_m * factor,
            depth_m: self.depth_m * factor,
            blocks: self.blocks.iter().map(|b| Block { min_m: p(b.min_m), max_m: p(b.max_m) }).collect(),
            pillars: self
                .pillars
                .iter()
                .map(|c| Pillar { centre_m: p(c.centre_m), radius_m: c.radius_m * factor })
                .collect(),
            start_m: p(self.start_m),
            goal_m: p(self.goal_m),
            floor_cell_m: self.floor_cell_m * factor,
        }
    }

    /// Distance from `origin` along `angle_rad` (from the x axis) to the first surface, metres;
    /// `None` when nothing lies within `max_range_m`.
    pub fn cast(&self, origin: [f64; 2], angle_rad: f64, max_range_m: f64) -> Option<f64> {
        let dir = [angle_rad.cos(), angle_rad.sin()];
        let mut best = exit_distance(origin, dir, [0.0, 0.0], [self.width_m, self.depth_m]);
        for b in &self.blocks {
            if let Some(t) = entry_distance(origin, dir, b.min_m, b.max_m) {
                best = best.min(t);
            }
        }
        for p in &self.pillars {
            if let Some(t) = circle_distance(origin, dir, p) {
                best = best.min(t);
            }
        }
        (best.is_finite() && best <= max_range_m).then_some(best)
    }
}

/// Distance along `dir` at which a ray from inside the box [`lo`, `hi`] leaves it (the walls).
fn exit_distance(o: [f64; 2], dir: [f64; 2], lo: [f64; 2], hi: [f64; 2]) -> f64 {
    let mut best = f64::INFINITY;
    for axis in 0..2 {
        let d = dir[axis];
        let t = if d > 1e-12 {
            (hi[axis] - o[axis]) / d
        } else if d < -1e-12 {
            (lo[axis] - o[axis]) / d
        } else {
            continue;
        };
        if t >= 0.0 {
            best = best.min(t);
        }
    }
    best
}

/// Distance along `dir` at which a ray from outside the box [`lo`, `hi`] enters it (slab test).
fn entry_distance(o: [f64; 2], dir: [f64; 2], lo: [f64; 2], hi: [f64; 2]) -> Option<f64> {
    let (mut near, mut far) = (f64::NEG_INFINITY, f64::INFINITY);
    for axis in 0..2 {
        let d = dir[axis];
        if d.abs() < 1e-12 {
            if o[axis] < lo[axis] || o[axis] > hi[axis] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[axis] - o[axis]) / d, (hi[axis] - o[axis]) / d);
        near = near.max(a.min(b));
        far = far.min(a.max(b));
    }
    (near <= far && near > 0.0).then_some(near)
}

fn circle_distance(o: [f64; 2], dir: [f64; 2], p: &Pillar) -> Option<f64> {
    let f = [o[0] - p.centre_m[0], o[1] - p.centre_m[1]];
    let b = f[0] * dir[0] + f[1] * dir[1];
    let c = f[0] * f[0] + f[1] * f[1] - p.radius_m * p.radius_m;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t > 0.0).then_some(t)
}

/// The floor as a grid of square cells, some of them rough (uneven terrain).
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    cell_m: f64,
    cols: usize,
    rows: usize,
    rough: Vec<bool>,
}

impl Terrain {
    /// Side of a floor cell of the Husky's hall, metres: crossing a patch at the rough-terrain
    /// speed takes about as long as the health window (ten one-second ticks), as a stretch of
    /// rough ground would.
    pub const CELL_M: f64 = 2.0;

    /// A floor of cells of the arena's [`Arena::floor_cell_m`] with `share` (0–1) of them
    /// rough, drawn from `rng`.
    ///
    /// The cells are taken in the order of one random permutation, so for a given `rng` a larger
    /// share contains every patch of a smaller one: the levels of an experiment differ only by
    /// the patches added, and T_comp grows with the level within a trial.
    pub fn new(arena: &Arena, share: f64, rng: &mut ChaCha8Rng) -> Self {
        let cell_m = arena.floor_cell_m;
        // Less a hair, so that a scaled arena (9.600000000000001 m of 0.8 m cells) does not get
        // a column outside its walls.
        let cols = (arena.width_m / cell_m - 1e-9).ceil().max(1.0) as usize;
        let rows = (arena.depth_m / cell_m - 1e-9).ceil().max(1.0) as usize;
        let mut order: Vec<usize> = (0..cols * rows).collect();
        order.shuffle(rng);
        let count = (share.clamp(0.0, 1.0) * order.len() as f64).round() as usize;
        let mut rough = vec![false; cols * rows];
        for &cell in order.iter().take(count) {
            rough[cell] = true;
        }
        Self { cell_m, cols, rows, rough }
    }

    /// Whether the floor at (`x_m`, `y_m`) is rough; outside the grid it is not.
    pub fn is_rough(&self, x_m: f64, y_m: f64) -> bool {
        if x_m < 0.0 || y_m < 0.0 {
            return false;
        }
        let (c, r) = ((x_m / self.cell_m) as usize, (y_m / self.cell_m) as usize);
        c < self.cols && r < self.rows && self.rough[r * self.cols + c]
    }

    /// Fraction of the floor that is rough.
    pub fn share(&self) -> f64 {
        self.rough.iter().filter(|r| **r).count() as f64 / self.rough.len().max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng as _;

    #[test]
    fn rays_hit_the_walls_boxes_and_pillars_at_their_distances() {
        let a = Arena::hall();
        let o = a.start_m;
        // East along the lane: the east wall, 22.5 m away (beyond a 20 m laser).
        assert_eq!(a.cast(o, 0.0, 20.0), None);
        assert!((a.cast(o, 0.0, 30.0).unwrap() - 22.5).abs() < 1e-9);
        // South: the wall at 1.25 m; north from beside a box: the box's south face.
        assert!((a.cast(o, -std::f64::consts::FRAC_PI_2, 20.0).unwrap() - 1.25).abs() < 1e-9);
        let r = a.cast([4.5, 1.25], std::f64::consts::FRAC_PI_2, 20.0).unwrap();
        assert!((r - 1.25).abs() < 1e-9, "{r}");
        // At a pillar's centre line: its near surface.
        let r = a.cast([6.0, 4.0], std::f64::consts::FRAC_PI_2, 20.0).unwrap();
        assert!((r - 1.7).abs() < 1e-9, "{r}");
    }

    #[test]
    fn terrain_shares_nest_for_one_seed() {
        let a = Arena::hall();
        let small = Terrain::new(&a, 0.15, &mut ChaCha8Rng::seed_from_u64(3));
        let large = Terrain::new(&a, 0.45, &mut ChaCha8Rng::seed_from_u64(3));
        assert!((small.share() - 0.15).abs() < 0.01 && (large.share() - 0.45).abs() < 0.01);
        for (s, l) in small.rough.iter().zip(&large.rough) {
            assert!(!s || *l);
        }
        assert!(!Terrain::new(&a, 0.0, &mut ChaCha8Rng::seed_from_u64(3)).is_rough(5.0, 1.0));
    }
}
