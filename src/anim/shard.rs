//! One task's share of an animation rendered by a job array: `--shard K/N` is the K-th of N
//! interleaved slices of the frames (K from 1), and `--shard auto` reads K and N from the
//! scheduler that started the task (a Slurm array job or a Kubernetes indexed Job).
//!
//! Interleaved, not contiguous: task K renders frames K, K + N, K + 2N, … The cost of a frame
//! changes along the animation (the block falls, bursts and its shards spread over the floor), so
//! contiguous slices would give the slow frames to a few tasks and keep the others waiting for
//! them; interleaved slices give every task the same mix. A job array cut short also leaves
//! frames spread over the whole motion rather than a finished beginning and nothing after it.

use std::fmt;

use super::resume::FrameRange;

/// The K-th (1-based) of N interleaved slices of the frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

/// Why a shard could not be had.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("--shard {0}: expected K/N, the K-th of N slices of the frames (e.g. 2/4), or auto")]
    Syntax(String),
    #[error("--shard {index}/{count}: K/N needs 1 ≤ K ≤ N (K counts from 1: the shards of 4 are 1/4 … 4/4)")]
    Range { index: u64, count: u64 },
    #[error(
        "--shard auto: no job array found (neither SLURM_ARRAY_TASK_ID of a Slurm array job nor \
         JOB_COMPLETION_INDEX of a Kubernetes indexed Job is set); give --shard K/N"
    )]
    NoScheduler,
    #[error("--shard auto: {0}")]
    Environment(String),
}

impl Shard {
    pub fn new(index: u64, count: u64) -> Result<Shard, ShardError> {
        if count == 0 || index == 0 || index > count {
            return Err(ShardError::Range { index, count });
        }
        Ok(Shard { index, count })
    }

    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax(s.to_string());
        let (k, n) = s.split_once('/').ok_or_else(syntax)?;
        let number = |t: &str| t.trim().parse::<u64>().map_err(|_| syntax());
        Shard::new(number(k)?, number(n)?)
    }

    /// Whether the frame with 0-based position `offset` in the rendered range is this shard's.
    fn owns(&self, offset: u64) -> bool {
        offset % self.count == self.index - 1
    }

    /// This shard's frames of `range`: its K-th, (K + N)-th, … frames.
    pub fn frames(self, range: FrameRange) -> impl Iterator<Item = u64> {
        let first = range.first;
        (first..=range.last).filter(move |&k| self.owns(k - first))
    }

    /// The shard of the task that the scheduler's environment describes; `lookup` reads a variable
    /// (`std::env::var` in the CLI). Slurm: `SLURM_ARRAY_TASK_ID` among `SLURM_ARRAY_TASK_COUNT`
    /// IDs from `SLURM_ARRAY_TASK_MIN` in steps of `SLURM_ARRAY_TASK_STEP` (1 when unset; IDs need
    /// not start at 0 or 1). Kubernetes: the 0-based `JOB_COMPLETION_INDEX` of an indexed Job,
    /// which does not say the number of completions: that is `count`.
    pub fn from_scheduler(
        lookup: impl Fn(&str) -> Option<String>,
        count: Option<u64>,
    ) -> Result<Shard, ShardError> {
        let number = |name: &str| -> Result<Option<u64>, ShardError> {
            let Some(text) = lookup(name) else {
                return Ok(None);
            };
            text.trim()
                .parse()
                .map(Some)
                .map_err(|_| ShardError::Environment(format!("{name} = `{text}` is not a whole number ≥ 0")))
        };
        let required = |name: &str, from: &str| -> Result<u64, ShardError> {
            number(name)?.ok_or_else(|| ShardError::Environment(format!("{from} is set but {name} is not")))
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let first = required("SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_ID")?;
            let tasks = required("SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_ID")?;
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            if let Some(c) = count.filter(|&c| c != tasks) {
                return Err(ShardError::Environment(format!(
                    "--shard-count {c} differs from the {tasks} tasks of the Slurm array"
                )));
            }
            let offset = id.checked_sub(first).filter(|o| o % step == 0);
            let index = offset.map(|o| o / step + 1).filter(|&k| k <= tasks);
            return index.map(|k| Shard::new(k, tasks)).unwrap_or_else(|| {
                Err(ShardError::Environment(format!(
                    "task {id} is not one of the {tasks} IDs from {first} in steps of {step}: an \
                     array of evenly spaced IDs is needed (e.g. --array=0-7 or --array=1-15:2)"
                )))
            });
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = match count {
                Some(c) => c,
                None => number("ICEFALL_SHARD_COUNT")?.ok_or_else(|| {
                    ShardError::Environment(
                        "JOB_COMPLETION_INDEX is set but not the number of tasks: give \
                         --shard-count N (the Job's completions) or set ICEFALL_SHARD_COUNT"
                            .into(),
                    )
                })?,
            };
            return Shard::new(index + 1, count).map_err(|_| {
                ShardError::Environment(format!(
                    "JOB_COMPLETION_INDEX {index} is not below the {count} tasks of the Job"
                ))
            });
        }
        Err(ShardError::NoScheduler)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        |name| vars.iter().find(|(k, _)| *k == name).map(|(_, v)| v.to_string())
    }

    #[test]
    fn shards_cover_every_frame_once_interleaved() {
        let range = FrameRange::all(10);
        let shards: Vec<Vec<u64>> = (1..=4)
            .map(|k| Shard::new(k, 4).unwrap().frames(range).collect())
            .collect();
        assert_eq!(shards, [vec![1, 5, 9], vec![2, 6, 10], vec![3, 7], vec![4, 8]]);
        // Of a frame range, the slices start at its first frame.
        let range: FrameRange = "11..15".parse().unwrap();
        let second: Vec<u64> = Shard::new(2, 2).unwrap().frames(range).collect();
        assert_eq!(second, [12, 14]);
        // More shards than frames: the last ones are empty, not an error.
        assert_eq!(Shard::new(3, 3).unwrap().frames(FrameRange::all(2)).count(), 0);
    }

    #[test]
    fn bad_shards_are_refused() {
        assert_eq!(Shard::parse("2/4"), Ok(Shard { index: 2, count: 4 }));
        assert_eq!(Shard::parse(" 4 / 4 "), Ok(Shard { index: 4, count: 4 }));
        for bad in ["0/4", "5/4", "1/0", "0/0"] {
            assert!(
                matches!(Shard::parse(bad), Err(ShardError::Range { .. })),
                "{bad}"
            );
        }
        for bad in ["x/y", "2", "", "-1/4", "1/4/5", "2.0/4"] {
            assert!(matches!(Shard::parse(bad), Err(ShardError::Syntax(_))), "{bad}");
        }
        let msg = Shard::parse("0/4").unwrap_err().to_string();
        assert!(
            msg.contains("K counts from 1") && msg.contains("1 ≤ K ≤ N"),
            "{msg}"
        );
    }

    #[test]
    fn slurm_array_ids_need_not_start_at_zero() {
        let slurm = |id: &'static str| {
            [
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "3"),
                ("SLURM_ARRAY_TASK_MAX", "6"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]
        };
        for (id, k) in [("3", 1), ("4", 2), ("6", 4)] {
            assert_eq!(
                Shard::from_scheduler(env(&slurm(id)), None),
                Ok(Shard::new(k, 4).unwrap())
            );
        }
        // --array=1-7:2 gives the IDs 1, 3, 5, 7.
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ];
        assert_eq!(
            Shard::from_scheduler(env(&stepped), None),
            Ok(Shard::new(3, 4).unwrap())
        );
        // An ID outside the array, or between its steps, is not guessed at.
        for id in ["2", "7"] {
            let e = Shard::from_scheduler(env(&slurm(id)), None).unwrap_err();
            assert!(matches!(e, ShardError::Environment(_)), "{id}: {e}");
        }
        let e = Shard::from_scheduler(env(&[("SLURM_ARRAY_TASK_ID", "3")]), None).unwrap_err();
        assert!(e.to_string().contains("SLURM_ARRAY_TASK_MIN"), "{e}");
        let e = Shard::from_scheduler(env(&slurm("4")), Some(5)).unwrap_err();
        assert!(e.to_string().contains("--shard-count 5"), "{e}");
    }

    #[test]
    fn kubernetes_indexes_count_from_zero_with_the_count_given() {
        let k8s = [("JOB_COMPLETION_INDEX", "3")];
        assert_eq!(
            Shard::from_scheduler(env(&k8s), Some(4)),
            Ok(Shard::new(4, 4).unwrap())
        );
        let with_var = [("JOB_COMPLETION_INDEX", "0"), ("ICEFALL_SHARD_COUNT", "2")];
        assert_eq!(
            Shard::from_scheduler(env(&with_var), None),
            Ok(Shard::new(1, 2).unwrap())
        );
        let e = Shard::from_scheduler(env(&k8s), None).unwrap_err();
        assert!(e.to_string().contains("--shard-count"), "{e}");
        let e = Shard::from_scheduler(env(&k8s), Some(3)).unwrap_err();
        assert!(e.to_string().contains("not below the 3 tasks"), "{e}");
        let bad = [("JOB_COMPLETION_INDEX", "two")];
        assert!(Shard::from_scheduler(env(&bad), Some(3)).is_err());
    }

    #[test]
    fn no_scheduler_is_an_error() {
        assert_eq!(
            Shard::from_scheduler(env(&[]), Some(4)),
            Err(ShardError::NoScheduler)
        );
    }
}
