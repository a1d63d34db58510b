//! SPL, the paper's success weighted by path length, of one episode.

/// SPL of one episode: S · o / max(l, o).
pub fn spl(success: bool, shortest: f32, path: f32) -> f32 {
    if !success {
        return 0.0;
    }
    let denom = path.max(shortest);
    if denom <= 0.0 { 1.0 } else { shortest / denom }
}
