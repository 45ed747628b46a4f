//! The drawings live in the `mmr-render` crate; re-exported so `render::...` keeps working
//! in this binary (`render::render_file` is the one-line hook for `mmr run`).

pub use mmr_render::*;
