//! Where outputs go, and the commands that reproduce one of them.

use std::path::{Path, PathBuf};

use wmr_sweep::output::shard_dir_name;

use crate::fail::Fail;

/// Create `dir` (and its parents) or say why it cannot be.
pub fn create_dir(dir: &Path) -> Result<(), Fail> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Fail::Run(format!("cannot create the output folder {}: {e}", dir.display())))?;
    if !dir.is_dir() {
        return Err(Fail::Run(format!("the output path {} is not a folder", dir.display())));
    }
    Ok(())
}

/// A sweep's default folder: `out/sweep-<file stem>`, or its `shard-I-of-N` subfolder.
pub fn default_dir(file: &Path, shard: Option<(u64, u64)>) -> PathBuf {
    let stem = file.file_stem().map_or("sweep".into(), |s| s.to_string_lossy().to_string());
    let d = Path::new("out").join(format!("sweep-{stem}"));
    match shard {
        Some((i, n)) => d.join(shard_dir_name(i, n)),
        None => d,
    }
}

/// A word for a POSIX shell: as it is when it holds nothing the shell would read, else in
/// single quotes.
pub fn shell_word(s: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_./=:,+-@%".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// `wmr sweep FILE [--set K=V]...`: the start of the command that replays one episode of a
/// sweep (the report appends `--episode N --law L --out DIR`).
pub fn replay_prefix(file: &Path, set: &[String]) -> String {
    let mut c = format!("wmr sweep {}", shell_word(&file.display().to_string()));
    for s in set {
        c.push_str(" --set ");
        c.push_str(&shell_word(s));
    }
    c
}

/// The folder an episode's replay goes to beside a sweep's folder `dir`.
pub fn episode_dir(dir: &Path, episode: u64, law: &str) -> PathBuf {
    dir.join(format!("episode-{episode}-{law}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words() {
        assert_eq!(shell_word("sweeps/random-field.toml"), "sweeps/random-field.toml");
        assert_eq!(shell_word("robot.torque_limit=1.5"), "robot.torque_limit=1.5");
        assert_eq!(shell_word("a b"), "'a b'");
        assert_eq!(shell_word("it's"), "'it'\\''s'");
        assert_eq!(shell_word("x=\"s\""), "'x=\"s\"'");
        assert_eq!(shell_word(""), "''");
        assert_eq!(
            replay_prefix(Path::new("my sweeps/f.toml"), &["robot.mass=12.0".into()]),
            "wmr sweep 'my sweeps/f.toml' --set robot.mass=12.0"
        );
    }
}
