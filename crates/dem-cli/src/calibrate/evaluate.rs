//! Running the case at given parameter values: one folder per evaluation
//! (`eval-07/`, its `config.toml` the user's config file with the
//! parameters set) and one run of the case per seed in it (`eval-07/seed-3/`,
//! the case's usual outputs), on a pool of workers.
//!
//! A run whose folder is finished is read back, one with a checkpoint is
//! resumed (`--resume`), any other runs (from scratch, replacing what a
//! killed run left).

use super::spec::{self, Parameter, Target};
use crate::cases::named::CaseName;
use crate::cases::CaseArgs;
use crate::error::CliError;
use crate::laws::Laws;
use crate::run_folder;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// One target figure over the seeds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Figure {
    /// Mean over the seeds that ran (`None`: none did).
    pub mean: Option<f64>,
    /// Sample standard deviation over them (`None` with fewer than two).
    pub std: Option<f64>,
    /// Per seed, in the order of the seeds (`None`: that run failed or did not measure it).
    pub values: Vec<Option<f64>>,
}

impl Figure {
    /// The figure of `values`.
    pub fn of(values: Vec<Option<f64>>) -> Self {
        let ran: Vec<f64> = values.iter().flatten().copied().collect();
        let n = ran.len() as f64;
        let mean = (!ran.is_empty()).then(|| ran.iter().sum::<f64>() / n);
        let std = mean
            .filter(|_| ran.len() > 1)
            .map(|m| (ran.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
        Figure { mean, std, values }
    }
}

/// A set of parameter values to run, in the folder `folder` of the calibration.
#[derive(Clone, Debug)]
pub struct Job {
    /// Folder name, relative to the calibration's.
    pub folder: String,
    /// Parameter values, in the order of the parameters.
    pub values: Vec<f64>,
}

/// How the runs of an evaluation are made.
pub struct Runner<'a> {
    /// The laws the case can name.
    pub laws: &'a Laws,
    /// The case.
    pub case: CaseName,
    /// The user's config file as a table (empty without `--config`).
    pub base_config: &'a toml::Table,
    /// The parameters.
    pub parameters: &'a [Parameter],
    /// The targets.
    pub targets: &'a [Target],
    /// Options of every run: `--quick`, `--particles`, checkpoints.
    pub case_args: CaseArgs,
    /// The calibration's folder.
    pub out: &'a Path,
    /// Runs at a time.
    pub jobs: usize,
    /// Threads per run.
    pub threads_per_run: usize,
    /// Continue runs left by an earlier invocation.
    pub resume: bool,
}

impl Runner<'_> {
    /// Writes each job's config file, runs every job at every seed of
    /// `seeds`, and gives per job and per target the [`Figure`].
    pub fn run(&self, jobs: &[Job], seeds: &[u64], say: &(dyn Fn(&str) + Sync)) -> Result<Vec<Vec<Figure>>, CliError> {
        let mut runs = Vec::new();
        for (j, job) in jobs.iter().enumerate() {
            let config = self.write_config(job)?;
            for (s, &seed) in seeds.iter().enumerate() {
                let dir = self.out.join(&job.folder).join(format!("seed-{seed}"));
                runs.push((j, s, seed, config.clone(), dir));
            }
        }
        let results: Mutex<Vec<Option<Vec<Option<f64>>>>> = Mutex::new(vec![None; runs.len()]);
        let first_error: Mutex<Option<CliError>> = Mutex::new(None);
        let next = AtomicUsize::new(0);
        let stop = AtomicBool::new(false);
        std::thread::scope(|scope| {
            for _ in 0..self.jobs.min(runs.len()) {
                scope.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= runs.len() || stop.load(Ordering::SeqCst) {
                        break;
                    }
                    let (_, _, seed, config, dir) = &runs[i];
                    match self.run_one(config, *seed, dir, say) {
                        Ok(figures) => {
                            let mut results = results.lock().expect("no worker panics holding it");
                            let done = results.iter().filter(|r| r.is_some()).count() + 1;
                            say(&self.run_line(dir, &figures, done, runs.len()));
                            results[i] = Some(figures);
                        }
                        Err(e) => {
                            stop.store(true, Ordering::SeqCst);
                            first_error.lock().expect("no worker panics holding it").get_or_insert(e);
                        }
                    }
                });
            }
        });
        if let Some(e) = first_error.into_inner().expect("workers have ended") {
            return Err(e);
        }
        let results = results.into_inner().expect("workers have ended");
        let mut figures = vec![vec![vec![None; seeds.len()]; self.targets.len()]; jobs.len()];
        for ((j, s, ..), result) in runs.iter().zip(results) {
            for (k, value) in result.expect("every run ended").into_iter().enumerate() {
                figures[*j][k][*s] = value;
            }
        }
        Ok(figures.into_iter().map(|per_target| per_target.into_iter().map(Figure::of).collect()).collect())
    }

    /// Refuses to read back the finished run in `dir` when it ran another
    /// config than `args` gives now (the calibration's proposals, or the
    /// program, changed since).
    fn check_finished_run(&self, dir: &Path, args: &CaseArgs) -> Result<(), CliError> {
        let copy = dir.join(crate::cases::phase::CONFIG_COPY);
        let text = std::fs::read_to_string(&copy).map_err(|e| CliError::Message(format!("{}: {e}", copy.display())))?;
        let ran: toml::Table = toml::from_str(&text)
            .map_err(|e| run_folder::cannot_resume(format!("{}: {}", copy.display(), e.message().trim())))?;
        if ran != self.case.config_table(args)? {
            return Err(run_folder::cannot_resume(format!(
                "{}: this run used another config than the calibration now gives it (its proposals or the \
                 program changed since it ran)",
                dir.display()
            )));
        }
        Ok(())
    }

    /// The progress line of a run in `dir` that ended with `figures`, the
    /// `done`-th of `of`: `eval-03/seed-2: angle_of_repose_deg = 41.23 (4/18 runs)`.
    fn run_line(&self, dir: &Path, figures: &[Option<f64>], done: usize, of: usize) -> String {
        let name = dir.strip_prefix(self.out).unwrap_or(dir).display();
        let values: Vec<String> = self
            .targets
            .iter()
            .zip(figures)
            .map(|(t, v)| v.map_or(format!("{} not measured", t.key), |v| format!("{} = {v:.4}", t.key)))
            .collect();
        format!("  {name}: {} ({done}/{of} runs)", values.join(", "))
    }

    /// The config file of `job`: the user's keys with the parameters set.
    fn write_config(&self, job: &Job) -> Result<PathBuf, CliError> {
        let table = spec::with_values(self.base_config, self.parameters, &job.values);
        let text = toml::to_string_pretty(&table).map_err(|e| CliError::Message(format!("config: {e}")))?;
        let dir = self.out.join(&job.folder);
        std::fs::create_dir_all(&dir).map_err(|e| CliError::Message(format!("{}: {e}", dir.display())))?;
        let name = format!("{}/config.toml", job.folder);
        run_folder::write_file(self.out, &name, text.as_bytes())?;
        Ok(self.out.join(name))
    }

    /// One run of the case with `config` and `seed` in `dir`: the target
    /// figures of its summary (`None` each when it blew up).
    fn run_one(
        &self,
        config: &Path,
        seed: u64,
        dir: &Path,
        say: &(dyn Fn(&str) + Sync),
    ) -> Result<Vec<Option<f64>>, CliError> {
        let finished = self.resume && run_folder::is_finished(dir)?;
        let resume = self.resume && !finished && dir.join(run_folder::CHECKPOINT).is_file();
        let args = CaseArgs {
            config: Some(config.to_path_buf()),
            seed: Some(seed),
            threads: Some(self.threads_per_run),
            out: Some(dir.to_path_buf()),
            quiet: true,
            json: false,
            resume,
            // A folder without a finished run or a checkpoint holds what a killed run left.
            overwrite: self.case_args.overwrite || (self.resume && !resume),
            ..self.case_args.clone()
        };
        if finished {
            self.check_finished_run(dir, &args)?;
        } else {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(self.threads_per_run)
                .build()
                .map_err(|e| CliError::Message(format!("cannot start worker threads: {e}")))?;
            match pool.install(|| self.case.run(self.laws, &args)) {
                Ok(()) => {}
                Err(CliError::BlowUp(e)) => {
                    say(&format!("{}: blew up ({e}); its figures count as not measured", dir.display()));
                    return Ok(vec![None; self.targets.len()]);
                }
                Err(e) => return Err(e),
            }
        }
        let summary: serde_json::Value = run_folder::read_summary(dir, "a case's summary")?;
        Ok(self.targets.iter().map(|t| figure_at(&summary, &t.key)).collect())
    }
}

/// The number at dotted path `key` of `summary` (`None`: absent or null).
fn figure_at(summary: &serde_json::Value, key: &str) -> Option<f64> {
    key.split('.').try_fold(summary, |v, part| v.get(part))?.as_f64()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_is_the_mean_and_sample_spread_of_the_seeds_that_ran() {
        let f = Figure::of(vec![Some(1.0), None, Some(3.0)]);
        assert_eq!((f.mean, f.std), (Some(2.0), Some(2f64.sqrt())));
        let one = Figure::of(vec![Some(5.0)]);
        assert_eq!((one.mean, one.std), (Some(5.0), None));
        assert_eq!(Figure::of(vec![None, None]).mean, None);
        let summary = serde_json::json!({"a": 1.5, "b": {"c": 2}, "d": null});
        assert_eq!(figure_at(&summary, "a"), Some(1.5));
        assert_eq!(figure_at(&summary, "b.c"), Some(2.0));
        assert_eq!(figure_at(&summary, "d"), None);
        assert_eq!(figure_at(&summary, "e.f"), None);
    }
}
