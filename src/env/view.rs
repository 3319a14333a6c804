//! What a viewer needs to draw an environment, as plain data. Drawing itself lives with the
//! screen; an environment only says where things are.

/// A snapshot of an environment's drawable state.
#[derive(Clone, Debug, PartialEq)]
pub enum View {
    /// Cart position (m) and pole angle (rad, 0 upright, positive leaning right).
    CartPole {
        x: f64,
        theta: f64,
        x_threshold: f64,
        theta_threshold: f64,
    },
    /// Car position on the track `min..max`, whose height is `sin(3 x)`; the flag at `goal`.
    MountainCar {
        position: f64,
        velocity: f64,
        min: f64,
        max: f64,
        goal: f64,
    },
    /// Link angles: `theta1` from straight down, `theta2` relative to link 1.
    Acrobot {
        theta1: f64,
        theta2: f64,
        link1: f64,
        link2: f64,
    },
    /// FrozenLake, CliffWalking and the Maze.
    Grid(GridView),
    Taxi(TaxiView),
    /// Both hands, in the order their cards were drawn, and their sums (an ace counted as 11
    /// where it fits).
    Blackjack {
        player: Vec<u8>,
        dealer: Vec<u8>,
        player_sum: u32,
        dealer_sum: u32,
    },
}

/// A rectangular grid world: one tile letter per cell and where the agent stands.
#[derive(Clone, Debug, PartialEq)]
pub struct GridView {
    pub rows: usize,
    pub cols: usize,
    /// Row-major tile letters: FrozenLake's `S F H G`, CliffWalking's `S . C G`, the Maze's
    /// `S O W F G`.
    pub tiles: Vec<u8>,
    /// (row, col) of the agent.
    pub agent: (usize, usize),
    /// Cells whose item the agent has collected (the Maze's flags).
    pub collected: Vec<(usize, usize)>,
}

impl GridView {
    pub fn tile(&self, row: usize, col: usize) -> u8 {
        self.tiles[row * self.cols + col]
    }
}

/// The taxi's position, the passenger (0..4 a landmark, 4 in the taxi) and the destination.
#[derive(Clone, Debug, PartialEq)]
pub struct TaxiView {
    pub row: usize,
    pub col: usize,
    pub passenger: usize,
    pub destination: usize,
    /// (row, col) of the landmarks R, G, Y, B.
    pub landmarks: [(usize, usize); 4],
    /// Gymnasium's text map (`+---------+`, `|R: | : :G|`, ...): walls are the `|` in it.
    pub map: &'static [&'static str],
}
