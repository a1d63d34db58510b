//! The pictures of an evaluation and the index page that shows them with the table.

use std::path::{Path, PathBuf};

use sacnav_shared::{GOAL_CLASSES, HomeConfig};
use sacnav_sim::home::{HomePngError, generate_home};

use crate::episode_png::write_episode_png;
use crate::episode_video::video_name;
use crate::metrics::EpisodeResult;
use sacnav_sim::spl;

/// Why the pages could not be written.
#[derive(Debug, thiserror::Error)]
pub enum EpisodePagesError {
    /// A file or the directory could not be written.
    #[error("writing {path}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A picture could not be drawn.
    #[error(transparent)]
    Png(#[from] HomePngError),
}

/// Writes a picture of each of the first `pictures` episodes of `results` into `dir`
/// (`episode-NNN.png`) and `index.md`: `title`, the Markdown `table`, then every picture with
/// its episode's outcome, and its video where `dir` holds one
/// ([`write_episode_videos`](crate::write_episode_videos)).
pub fn write_episode_pages(
    dir: &Path,
    title: &str,
    table: &str,
    results: &[EpisodeResult],
    pictures: usize,
    home_config: &HomeConfig,
) -> Result<(), EpisodePagesError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| EpisodePagesError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut index = format!("# {title}\n\n{table}\n");
    for r in results.iter().take(pictures) {
        let home = generate_home(r.spec.home, home_config);
        let Some(floor) = home.floors.get(r.spec.floor as usize) else {
            continue;
        };
        let name = format!("episode-{:03}.png", r.spec.index);
        write_episode_png(floor, r.spec.home, r, &dir.join(&name))?;
        index.push_str(&format!(
            "## Episode {} — home {} floor {}, goal {}, {}\n\nSPL {:.2}, {} steps, {:.1} m driven for {:.1} m needed, {} collisions\n\n![episode {}]({name})\n\n",
            r.spec.index,
            r.spec.home,
            r.spec.floor,
            GOAL_CLASSES[r.goal_class as usize],
            if r.success { "success" } else { "failure" },
            spl(r.success, r.start_distance, r.path_length),
            r.steps,
            r.path_length,
            r.start_distance,
            r.collisions,
            r.spec.index,
        ));
        let video = video_name(&r.spec);
        if dir.join(&video).is_file() {
            index.push_str(&format!(
                "![episode {} step by step]({video})\n\n",
                r.spec.index
            ));
        }
    }
    let path = dir.join("index.md");
    std::fs::write(&path, index).map_err(io(&path))
}
