//! An office-like floor of 20 m x 20 m as a ROS `map_server` map, made by rasterizing a
//! polygon scenario at 5 cm: outer walls, two inner walls with doorways, an L-shaped
//! counter, a U-shaped bay, desks, noise specks in free space (a SLAM map's stray hits)
//! and an unobserved (unknown) block. Shared by the occupancy tests and the bench.
#![allow(dead_code)]

use mmr_core::geometry::decompose::inside_even_odd;
use mmr_core::geometry::Point2;
use std::path::{Path, PathBuf};

/// Cell size (m).
pub const RESOLUTION_M: f64 = 0.05;
/// Cells per side (20 m).
pub const SIDE_CELLS: usize = 400;
/// Object start `[x, y, psi]` (lower-left room).
pub const START: [f64; 3] = [2.5, 2.5, 0.0];
/// Object goal `[x, y, psi]` (upper-right area).
pub const GOAL: [f64; 3] = [17.0, 17.0, 0.0];
/// Image value of an occupied, a free and an unknown pixel (ROS map_saver's).
pub const OCCUPIED: u8 = 0;
/// Free pixel value.
pub const FREE: u8 = 254;
/// Unknown pixel value.
pub const UNKNOWN: u8 = 205;

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point2> {
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
}

/// The office's obstacles (m), the scenario the map is a rasterization of.
pub fn office_polygons() -> Vec<Vec<Point2>> {
    let t = 0.2;
    vec![
        // outer walls
        rect(0.0, 0.0, 20.0, t),
        rect(0.0, 20.0 - t, 20.0, 20.0),
        rect(0.0, 0.0, t, 20.0),
        rect(20.0 - t, 0.0, 20.0, 20.0),
        // wall at y = 10 with doorways x in [4, 6.5] and [13.5, 16]
        rect(0.0, 9.9, 4.0, 10.1),
        rect(6.5, 9.9, 13.5, 10.1),
        rect(16.0, 9.9, 20.0, 10.1),
        // wall at x = 10 below it with a doorway y in [3, 5.5]
        rect(9.9, 0.0, 10.1, 3.0),
        rect(9.9, 5.5, 10.1, 9.9),
        // an L-shaped counter in the lower-left room
        vec![
            [5.5, 6.0],
            [8.5, 6.0],
            [8.5, 6.6],
            [6.1, 6.6],
            [6.1, 8.8],
            [5.5, 8.8],
        ],
        // a U-shaped bay in the upper room, open to the top
        vec![
            [9.0, 13.0],
            [12.0, 13.0],
            [12.0, 15.5],
            [11.4, 15.5],
            [11.4, 13.6],
            [9.6, 13.6],
            [9.6, 15.5],
            [9.0, 15.5],
        ],
        // desks
        rect(12.5, 6.5, 14.5, 7.5),
        rect(16.5, 2.0, 18.5, 3.0),
        rect(2.0, 16.5, 4.0, 17.5),
        // a column on the way
        vec![[15.0, 13.0], [15.6, 13.2], [15.4, 13.8], [14.9, 13.6]],
    ]
}

/// The unknown block `[x0, y0, x1, y1]` (m).
pub const UNKNOWN_BLOCK: [f64; 4] = [5.0, 14.0, 7.0, 15.5];

/// The pixel rows (row 0 at the top, as in the image): occupied where a cell's centre is
/// in an obstacle, unknown in [`UNKNOWN_BLOCK`], and about 60 noise specks (single
/// occupied cells, from a fixed pseudo-random sequence) in free space away from the
/// start, the goal and the doorways.
pub fn office_pixels() -> Vec<u8> {
    let polys = office_polygons();
    let refs: Vec<&[Point2]> = polys.iter().map(|p| p.as_slice()).collect();
    let n = SIDE_CELLS;
    let mut px = vec![FREE; n * n];
    let centre = |c: usize, r: usize| {
        [
            (c as f64 + 0.5) * RESOLUTION_M,
            (n as f64 - 1.0 - r as f64 + 0.5) * RESOLUTION_M,
        ]
    };
    for r in 0..n {
        for c in 0..n {
            let p = centre(c, r);
            if refs.iter().any(|poly| inside_even_odd(&[poly], p)) {
                px[r * n + c] = OCCUPIED;
            } else if p[0] > UNKNOWN_BLOCK[0]
                && p[0] < UNKNOWN_BLOCK[2]
                && p[1] > UNKNOWN_BLOCK[1]
                && p[1] < UNKNOWN_BLOCK[3]
            {
                px[r * n + c] = UNKNOWN;
            }
        }
    }
    let keep_clear = [
        [START[0], START[1]],
        [GOAL[0], GOAL[1]],
        [5.25, 10.0],
        [14.75, 10.0],
        [10.0, 4.25],
    ];
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut specks = 0;
    while specks < 60 {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let (c, r) = (
            (state % n as u64) as usize,
            ((state >> 20) % n as u64) as usize,
        );
        let p = centre(c, r);
        if px[r * n + c] != FREE
            || keep_clear
                .iter()
                .any(|k| (k[0] - p[0]).hypot(k[1] - p[1]) < 2.0)
        {
            continue;
        }
        px[r * n + c] = OCCUPIED;
        specks += 1;
    }
    px
}

/// Writes `office.pgm` (binary PGM) and `office.yaml` into `dir`; returns the YAML's path.
pub fn write_office_map(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let mut pgm = format!("P5\n{SIDE_CELLS} {SIDE_CELLS}\n255\n").into_bytes();
    pgm.extend(office_pixels());
    std::fs::write(dir.join("office.pgm"), pgm).unwrap();
    let yaml = "image: office.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    std::fs::write(dir.join("office.yaml"), yaml).unwrap();
    dir.join("office.yaml")
}

/// A scenario planning across the office map at `map` (a path relative to `dir`).
pub fn office_scenario_text(map: &str) -> String {
    format!(
        "name: office_map\nworld:\n  bounds: [0.0, 0.0, 20.0, 20.0]\n  occupancy_map: {map}\ntask:\n  start: [{}, {}, {}]\n  goal: [{}, {}, {}]\n",
        START[0], START[1], START[2], GOAL[0], GOAL[1], GOAL[2]
    )
}
