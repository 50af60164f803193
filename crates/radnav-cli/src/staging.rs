//! Output directories written all or nothing (SPEC section 6).
//!
//! A command that writes a set of files (`lander simulate`, `lander analyze`, `transit
//! simulate`, `transit analyze`, `report`) writes them into a staging directory beside
//! `--out` and moves them into place only when every file is complete:
//!
//! - when `--out` does not exist, the staging directory is renamed to it (one atomic
//!   rename);
//! - when it exists, it is filled: the files of the same name are replaced (each by an
//!   atomic rename) and its other files are left alone. The replaced files are moved
//!   aside first and put back if any move fails, so a failed commit leaves the old files
//!   as they were;
//! - a failed run — an error before the commit, or a panic — removes the staging
//!   directory ([`Drop`]) and leaves `--out` untouched: no truncated file, no mix of a new
//!   CSV beside an old summary.
//!
//! The staging directory is `.<name>.radnav-tmp-<pid>-<n>` in the parent of `--out` (the
//! same file system, so the renames are atomic). When `--out` exists but its parent is
//! not writable or on another file system (`--out` is a mount point), it is made inside
//! `--out` instead, and never moved there as an output.

use anyhow::{anyhow, bail, Context};
use std::ffi::OsString;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A staging directory for the outputs of one run; see the module docs.
#[derive(Debug)]
pub struct StagedDir {
    /// `--out` as given (for messages and the paths printed).
    target: PathBuf,
    /// `--out` resolved: canonical when it exists, else its canonical parent joined with
    /// its name.
    resolved: PathBuf,
    /// The staging root: `new/` holds the outputs, `old/` the replaced files during the
    /// commit.
    root: PathBuf,
}

/// Which file-name marker staging directories carry (tests look for leftovers by it).
pub const STAGING_MARKER: &str = ".radnav-tmp-";

impl StagedDir {
    /// Prepare the staging directory for the outputs destined for `out`.
    pub fn new(out: &Path) -> anyhow::Result<Self> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let shown = out.display();
        let (resolved, exists) = match fs::metadata(out) {
            Ok(m) if m.is_dir() => (
                fs::canonicalize(out).with_context(|| format!("cannot resolve {shown}"))?,
                true,
            ),
            Ok(_) => bail!("{shown} exists and is not a directory"),
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                let name = out
                    .file_name()
                    .ok_or_else(|| anyhow!("{shown}: not a directory name"))?;
                let parent = match out.parent() {
                    Some(p) if !p.as_os_str().is_empty() => p,
                    _ => Path::new("."),
                };
                fs::create_dir_all(parent).with_context(|| {
                    format!("cannot create output directory {}", parent.display())
                })?;
                let parent = fs::canonicalize(parent)
                    .with_context(|| format!("cannot resolve {}", parent.display()))?;
                (parent.join(name), false)
            }
            Err(e) => return Err(anyhow!("cannot use {shown}: {e}")),
        };
        let name = resolved
            .file_name()
            .map_or_else(|| OsString::from("out"), OsString::from);
        let mut root_name = OsString::from(".");
        root_name.push(&name);
        root_name.push(format!(
            "{STAGING_MARKER}{}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let beside = resolved.parent().map(|p| p.join(&root_name));
        let inside = resolved.join(&root_name);
        let root = match beside {
            Some(b) if !exists || same_device(&resolved, b.parent().unwrap_or(&resolved)) => {
                match fs::create_dir(&b) {
                    Ok(()) => b,
                    Err(e) if exists => {
                        fs::create_dir(&inside).map_err(|e2| {
                            anyhow!(
                                "cannot create a staging directory beside {shown} ({e}) or in it ({e2})"
                            )
                        })?;
                        inside
                    }
                    Err(e) => {
                        return Err(anyhow!(
                            "cannot create a staging directory {}: {e}",
                            b.display()
                        ))
                    }
                }
            }
            _ => {
                fs::create_dir(&inside).with_context(|| {
                    format!("cannot create a staging directory {}", inside.display())
                })?;
                inside
            }
        };
        let staged = Self {
            target: out.to_path_buf(),
            resolved,
            root,
        };
        fs::create_dir(staged.path())
            .with_context(|| format!("cannot create {}", staged.path().display()))?;
        Ok(staged)
    }

    /// Where the outputs are written until [`commit`](Self::commit).
    pub fn path(&self) -> PathBuf {
        self.root.join("new")
    }

    /// `--out` as given.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The final path of `p`, a path under [`path`](Self::path) (for messages: the files
    /// are announced where they will be, not where they are staged).
    pub fn final_path(&self, p: &Path) -> PathBuf {
        match p.strip_prefix(self.path()) {
            Ok(rel) => self.target.join(rel),
            Err(_) => p.to_path_buf(),
        }
    }

    /// Move the outputs into `--out` (see the module docs) and remove the staging
    /// directory. On error `--out` holds what it held before.
    pub fn commit(self) -> anyhow::Result<()> {
        let new = self.path();
        if fs::symlink_metadata(&self.resolved).is_err() && fs::rename(&new, &self.resolved).is_ok()
        {
            return Ok(());
        }
        let mut plan = Vec::new();
        plan_moves(&new, &self.resolved, Path::new(""), &mut plan)?;
        let old = self.root.join("old");
        let mut log: Vec<Move> = Vec::new();
        for rel in &plan {
            if let Err(e) = self.place(rel, &new, &old, &mut log) {
                let rollback = undo(&log, &new, &old, &self.resolved);
                return Err(match rollback {
                    Ok(()) => e,
                    Err(r) => e.context(format!(
                        "and restoring the previous files failed ({r}); they are in {}",
                        old.display()
                    )),
                })
                .with_context(|| {
                    format!("cannot move the outputs into {}", self.target.display())
                });
            }
        }
        Ok(())
    }

    /// Replace (or create) `--out`/`rel` with the staged `rel`, logging each rename.
    fn place(&self, rel: &Path, new: &Path, old: &Path, log: &mut Vec<Move>) -> anyhow::Result<()> {
        let dst = self.resolved.join(rel);
        if fs::symlink_metadata(&dst).is_ok() {
            let aside = old.join(rel);
            if let Some(p) = aside.parent() {
                fs::create_dir_all(p).with_context(|| format!("cannot create {}", p.display()))?;
            }
            fs::rename(&dst, &aside)
                .with_context(|| format!("cannot move {} aside", dst.display()))?;
            log.push(Move::Aside(rel.to_path_buf()));
        }
        fs::rename(new.join(rel), &dst)
            .with_context(|| format!("cannot move {} into place", dst.display()))?;
        log.push(Move::Placed(rel.to_path_buf()));
        Ok(())
    }
}

impl Drop for StagedDir {
    /// Remove the staging directory: after a commit only the replaced files are in it,
    /// after a failure the unfinished outputs.
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.root);
    }
}

/// One rename of a commit, for the rollback.
enum Move {
    /// `--out`/rel moved to old/rel.
    Aside(PathBuf),
    /// new/rel moved to `--out`/rel.
    Placed(PathBuf),
}

/// Undo the logged renames, last first.
fn undo(log: &[Move], new: &Path, old: &Path, target: &Path) -> io::Result<()> {
    let mut first_err = None;
    for m in log.iter().rev() {
        let r = match m {
            Move::Placed(rel) => fs::rename(target.join(rel), new.join(rel)),
            Move::Aside(rel) => fs::rename(old.join(rel), target.join(rel)),
        };
        if let (Err(e), None) = (r, &first_err) {
            first_err = Some(e);
        }
    }
    first_err.map_or(Ok(()), Err)
}

/// The staged paths to rename into `target`, relative, in name order: a staged file, or
/// a staged directory that `target` lacks, is one move; a staged directory that `target`
/// has is filled entry by entry. Anything that cannot be replaced (a directory where a
/// file goes, a file where a directory goes) is an error before anything moves.
fn plan_moves(
    new: &Path,
    target: &Path,
    rel: &Path,
    plan: &mut Vec<PathBuf>,
) -> anyhow::Result<()> {
    let dir = new.join(rel);
    let mut entries: Vec<_> = fs::read_dir(&dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .collect::<Result<_, _>>()
        .with_context(|| format!("cannot read {}", dir.display()))?;
    entries.sort_by_key(fs::DirEntry::file_name);
    for e in entries {
        let r = rel.join(e.file_name());
        let staged_dir = e
            .file_type()
            .with_context(|| format!("cannot read {}", e.path().display()))?
            .is_dir();
        let dst = target.join(&r);
        match fs::symlink_metadata(&dst) {
            Err(err) if err.kind() == io::ErrorKind::NotFound => plan.push(r),
            Err(err) => return Err(anyhow!("cannot inspect {}: {err}", dst.display())),
            Ok(m) if staged_dir && m.is_dir() => plan_moves(new, target, &r, plan)?,
            Ok(_) if staged_dir => bail!(
                "{} exists and is not a directory; cannot write the outputs under it",
                dst.display()
            ),
            Ok(m) if m.is_dir() => bail!(
                "{} is a directory; cannot replace it with an output file",
                dst.display()
            ),
            Ok(_) => plan.push(r),
        }
    }
    Ok(())
}

/// Whether `a` and `b` are on one file system (renames between them are atomic).
#[cfg(unix)]
fn same_device(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev(),
        _ => false,
    }
}

/// Whether `a` and `b` are on one file system (assumed on this platform).
#[cfg(not(unix))]
fn same_device(_: &Path, _: &Path) -> bool {
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("radnav-staging-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        let mut v = Vec::new();
        for e in fs::read_dir(dir).unwrap() {
            let e = e.unwrap();
            let n = e.file_name().to_string_lossy().into_owned();
            if n.contains(STAGING_MARKER) {
                v.push(n);
            }
            if e.file_type().unwrap().is_dir() {
                v.extend(leftovers(&e.path()));
            }
        }
        v
    }

    #[test]
    fn a_new_directory_appears_whole_on_commit() {
        let s = scratch("new");
        let out = s.join("out");
        let st = StagedDir::new(&out).unwrap();
        fs::write(st.path().join("a.csv"), "new a").unwrap();
        fs::create_dir(st.path().join("sub")).unwrap();
        fs::write(st.path().join("sub/b.svg"), "new b").unwrap();
        assert!(!out.exists(), "nothing is visible before the commit");
        assert_eq!(
            st.final_path(&st.path().join("sub/b.svg")),
            out.join("sub/b.svg")
        );
        st.commit().unwrap();
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "new a");
        assert_eq!(fs::read_to_string(out.join("sub/b.svg")).unwrap(), "new b");
        assert!(leftovers(&s).is_empty(), "{:?}", leftovers(&s));
        fs::remove_dir_all(&s).unwrap();
    }

    #[test]
    fn an_existing_directory_is_filled_and_keeps_its_other_files() {
        let s = scratch("fill");
        let out = s.join("out");
        fs::create_dir_all(out.join("sub")).unwrap();
        fs::write(out.join("a.csv"), "old a").unwrap();
        fs::write(out.join("mine.txt"), "keep").unwrap();
        fs::write(out.join("sub/mine.txt"), "keep too").unwrap();
        let st = StagedDir::new(&out).unwrap();
        fs::write(st.path().join("a.csv"), "new a").unwrap();
        fs::create_dir(st.path().join("sub")).unwrap();
        fs::write(st.path().join("sub/b.svg"), "new b").unwrap();
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "old a");
        st.commit().unwrap();
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "new a");
        assert_eq!(fs::read_to_string(out.join("sub/b.svg")).unwrap(), "new b");
        assert_eq!(fs::read_to_string(out.join("mine.txt")).unwrap(), "keep");
        assert_eq!(
            fs::read_to_string(out.join("sub/mine.txt")).unwrap(),
            "keep too"
        );
        assert!(leftovers(&s).is_empty(), "{:?}", leftovers(&s));
        fs::remove_dir_all(&s).unwrap();
    }

    #[test]
    fn a_dropped_stage_leaves_the_old_outputs_and_no_staging_directory() {
        let s = scratch("drop");
        let out = s.join("out");
        fs::create_dir_all(&out).unwrap();
        fs::write(out.join("a.csv"), "old a").unwrap();
        {
            let st = StagedDir::new(&out).unwrap();
            fs::write(st.path().join("a.csv"), "half").unwrap();
            assert_eq!(leftovers(&s).len(), 1);
        }
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "old a");
        assert!(leftovers(&s).is_empty(), "{:?}", leftovers(&s));
        fs::remove_dir_all(&s).unwrap();
    }

    #[test]
    fn a_directory_in_the_way_fails_the_commit_before_anything_moves() {
        let s = scratch("way");
        let out = s.join("out");
        fs::create_dir_all(out.join("z.svg")).unwrap();
        fs::write(out.join("z.svg/inner"), "user data").unwrap();
        fs::write(out.join("a.csv"), "old a").unwrap();
        let st = StagedDir::new(&out).unwrap();
        fs::write(st.path().join("a.csv"), "new a").unwrap();
        fs::write(st.path().join("z.svg"), "new z").unwrap();
        let e = format!("{:#}", st.commit().unwrap_err());
        assert!(e.contains("z.svg") && e.contains("is a directory"), "{e}");
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "old a");
        assert_eq!(
            fs::read_to_string(out.join("z.svg/inner")).unwrap(),
            "user data"
        );
        assert!(leftovers(&s).is_empty(), "{:?}", leftovers(&s));
        fs::remove_dir_all(&s).unwrap();
    }

    #[test]
    fn a_failed_move_is_rolled_back() {
        let s = scratch("rollback");
        let out = s.join("out");
        fs::create_dir_all(&out).unwrap();
        fs::write(out.join("a.csv"), "old a").unwrap();
        fs::write(out.join("b.csv"), "old b").unwrap();
        let st = StagedDir::new(&out).unwrap();
        fs::write(st.path().join("a.csv"), "new a").unwrap();
        fs::write(st.path().join("b.csv"), "new b").unwrap();
        // a.csv is placed, then b.csv's staged file is gone: the move fails midway.
        let new = st.path();
        let old = st.root.join("old");
        let mut log = Vec::new();
        st.place(Path::new("a.csv"), &new, &old, &mut log).unwrap();
        fs::remove_file(new.join("b.csv")).unwrap();
        assert!(st.place(Path::new("b.csv"), &new, &old, &mut log).is_err());
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "new a");
        undo(&log, &new, &old, &st.resolved).unwrap();
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "old a");
        assert_eq!(fs::read_to_string(out.join("b.csv")).unwrap(), "old b");
        drop(st);
        assert!(leftovers(&s).is_empty(), "{:?}", leftovers(&s));
        fs::remove_dir_all(&s).unwrap();
    }

    #[test]
    fn a_file_named_like_the_output_directory_is_an_error() {
        let s = scratch("file");
        let out = s.join("out");
        fs::write(&out, "x").unwrap();
        let e = StagedDir::new(&out).unwrap_err().to_string();
        assert!(e.contains("not a directory"), "{e}");
        assert!(leftovers(&s).is_empty());
        fs::remove_dir_all(&s).unwrap();
    }
}
