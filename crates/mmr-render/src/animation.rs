//! The animated GIF of a run: one snapshot frame (without caption text) every few steps.

use crate::analysis::Scene;
use crate::error::{RenderError, Result};
use crate::raster;
use crate::svg::{snapshot_svg, SnapshotStyle};

/// Options of the animation.
#[derive(Debug, Clone, Copy)]
pub struct GifOptions {
    /// Pixels of the longer world side.
    pub size_px: f64,
    /// Most frames in the GIF (the steps are subsampled evenly).
    pub max_frames: usize,
    /// Playback speed-up over real time.
    pub speedup: f64,
}

impl Default for GifOptions {
    fn default() -> Self {
        Self {
            size_px: 360.0,
            max_frames: 90,
            speedup: 6.0,
        }
    }
}

/// Encodes the run as an animated GIF (looping), returns its bytes.
pub fn gif_bytes(scene: &Scene, opts: &GifOptions) -> Result<Vec<u8>> {
    let n = scene.frames.len();
    let count = n.min(opts.max_frames.max(2));
    let picks: Vec<usize> = if n <= 1 {
        vec![0]
    } else {
        (0..count)
            .map(|j| j * (n - 1) / (count - 1).max(1))
            .collect()
    };
    let style = SnapshotStyle {
        size_px: opts.size_px,
        regions: true,
        predictions: true,
        arm_circles: false,
        caption: true,
    };
    let mut out = Vec::new();
    let err = |e: gif::EncodingError| RenderError::Raster {
        what: "run.gif".into(),
        message: e.to_string(),
    };
    let render = |k: usize| raster::pixmap(&snapshot_svg(scene, k, &style), 1.0, "run.gif frame");
    let first = render(picks[0])?;
    let (w, h) = (first.width(), first.height());
    let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
        return Err(RenderError::Raster {
            what: "run.gif".into(),
            message: format!("frame {w}x{h} too large for GIF"),
        });
    };
    {
        let mut enc = gif::Encoder::new(&mut out, w16, h16, &[]).map_err(err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        let mut next = Some(first);
        for (j, &k) in picks.iter().enumerate() {
            let pm = match next.take() {
                Some(p) => p,
                None => render(k)?,
            };
            if pm.width() != w || pm.height() != h {
                return Err(RenderError::Raster {
                    what: "run.gif".into(),
                    message: "frames of different sizes".into(),
                });
            }
            let mut rgba = pm.take();
            let mut frame = gif::Frame::from_rgba_speed(w16, h16, &mut rgba, 20);
            let next_t = picks
                .get(j + 1)
                .map_or(scene.frames[k].t + 1.0, |&m| scene.frames[m].t);
            let dt = ((next_t - scene.frames[k].t) / opts.speedup).max(0.02);
            frame.delay = if j + 1 == picks.len() {
                200
            } else {
                (dt * 100.0).round().min(65535.0) as u16
            };
            enc.write_frame(&frame).map_err(err)?;
        }
    }
    Ok(out)
}
