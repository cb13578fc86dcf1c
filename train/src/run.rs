//! A training run's folder: resume from its checkpoint, log each step (CSV and a progress bar),
//! write checkpoints (network and Adam state, then the step, so a cut run resumes from the last
//! complete one) and draw the loss curve. Shared by every network's training.

use crate::draw::Canvas;
use crate::prefetch::{self, Prefetched};
use anyhow::{Context, Result};
use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::store::ModuleRecord;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// An open run.
pub struct Run<M> {
    /// The network being trained.
    pub net: M,
    /// Its optimiser.
    pub optim: ModuleOptimizer,
    /// The step the run starts (or resumes) at.
    pub start: usize,
    name: String,
    out: PathBuf,
    log: File,
    bar: indicatif::ProgressBar,
    t0: Instant,
}

impl<M: Module + Clone> Run<M> {
    /// Open `out` for a network called `name`; resume from its checkpoint when there is one
    /// (an error when the checkpoint does not fit `net`'s shapes). A folder without a
    /// checkpoint starts from the weights in `init` when given (fine-tuning, e.g. from a
    /// shipped `static/models/*.bpk`), else from `net` as it is; a resumed run ignores `init`.
    pub fn open(
        out: &Path,
        name: &str,
        mut net: M,
        total: usize,
        init: Option<&Path>,
    ) -> Result<Self> {
        std::fs::create_dir_all(out)?;
        if let Some(init) = init.filter(|_| !has_checkpoint(out, name)) {
            net = load_module(net, init)?;
            println!("starting from {}", init.display());
        }
        let mut start = 0;
        let mut optim = AdamConfig::new().init();
        let state = std::fs::read_to_string(out.join("state.json"));
        let weights = out.join(format!("{name}.bpk"));
        if let Ok(state) = state {
            // A state file promises a checkpoint: one that will not load is an error, never a
            // silent fresh start over the folder's log and curve.
            let rec = ModuleRecord::load(&weights).map_err(|e| {
                anyhow::anyhow!(
                    "{}: state.json names a checkpoint, but {} does not load ({e}); move the folder \
                     aside to start afresh",
                    out.display(),
                    weights.display()
                )
            })?;
            net = net.try_load_record(rec).map_err(|e| {
                anyhow::anyhow!(
                    "{}: checkpoint does not fit this config: {e}",
                    out.display()
                )
            })?;
            let v: serde_json::Value = serde_json::from_str(&state)?;
            start = v["step"].as_u64().unwrap_or(0) as usize;
            if let Ok(o) = optim.clone().load(out.join("adam.bpk")) {
                optim = o;
            }
            println!("resuming {} at step {start}", out.display());
        }
        let log_path = out.join("log.csv");
        if start > 0 {
            // A run cut after its last checkpoint logged steps it will now redo: keep the log to the
            // checkpoint so each step appears once.
            if let Ok(text) = std::fs::read_to_string(&log_path) {
                let kept: Vec<&str> = text
                    .lines()
                    .filter(|l| {
                        l.split(',')
                            .next()
                            .and_then(|s| s.parse::<usize>().ok())
                            .is_none_or(|s| s <= start)
                    })
                    .collect();
                std::fs::write(&log_path, kept.join("\n") + "\n")?;
            }
        }
        let mut log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)?;
        if start == 0 {
            writeln!(log, "step,label,loss,seconds")?;
        }
        let bar = indicatif::ProgressBar::new(total as u64);
        bar.set_position(start as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{name} [{{bar:30}}] {{pos}}/{{len}} {{elapsed_precise}} eta {{eta}} {{msg}}"
            ))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Ok(Self {
            net,
            optim,
            start,
            name: name.to_string(),
            out: out.to_path_buf(),
            log,
            bar,
            t0: Instant::now(),
        })
    }

    /// Log step `step` (1-based) with its loss.
    pub fn record(&mut self, step: usize, label: &str, loss: f32) -> Result<()> {
        writeln!(
            self.log,
            "{step},{label},{loss:.6},{:.1}",
            self.t0.elapsed().as_secs_f64()
        )?;
        self.bar.set_message(format!("loss {loss:.4} ({label})"));
        self.bar.inc(1);
        Ok(())
    }

    /// Write the checkpoint for `step` and redraw the loss curve.
    pub fn checkpoint(&self, step: usize) -> Result<()> {
        save_module(&self.net, &self.out.join(format!("{}.bpk", self.name)))?;
        let tmp = self.out.join("adam.bpk.tmp");
        self.optim
            .save(&tmp)
            .map_err(|e| anyhow::anyhow!("saving optimiser: {e}"))?;
        std::fs::rename(&tmp, self.out.join("adam.bpk"))?;
        std::fs::write(
            self.out.join("state.json"),
            serde_json::json!({ "step": step }).to_string(),
        )?;
        draw_curve(
            &self.out.join("log.csv"),
            &self.out.join("loss.png"),
            &self.name,
        )
    }

    /// Train from [`Run::start`] to `steps`, then end the run and return the network. Each
    /// step's batch is made ahead by `make(step)` on [`prefetch::workers`] threads
    /// ([`Prefetched`]); `step_fn(net, optimiser, step, batch)` takes the optimiser step and
    /// returns the network, the step's label for the log and its loss. Every step is logged, and a
    /// checkpoint is written every `every` steps and after the last. A batch that cannot be made
    /// stops the run with its error (the last checkpoint stays, for a resume).
    pub fn train<B, F>(
        mut self,
        steps: usize,
        every: usize,
        make: &(impl Fn(usize) -> Result<B> + Sync),
        mut step_fn: F,
    ) -> Result<M>
    where
        B: Send,
        F: FnMut(M, &mut ModuleOptimizer, usize, B) -> (M, &'static str, f32),
    {
        anyhow::ensure!(every > 0, "the checkpoint interval must be at least 1 step");
        std::thread::scope(|scope| {
            let queue = Prefetched::start(scope, self.start..steps, prefetch::workers(), make);
            for (step, batch) in queue {
                let (net, label, loss) = step_fn(self.net, &mut self.optim, step, batch?);
                self.net = net;
                self.record(step + 1, label, loss)?;
                if (step + 1) % every == 0 || step + 1 == steps {
                    self.checkpoint(step + 1)?;
                }
            }
            Ok(self.finish())
        })
    }

    /// End the run, returning the network.
    pub fn finish(self) -> M {
        self.bar.finish();
        self.net
    }
}

/// Whether the run folder `out` holds a checkpoint of the network `name` that [`Run::open`]
/// resumes from (its state file and weights).
pub fn has_checkpoint(out: &Path, name: &str) -> bool {
    out.join("state.json").is_file() && out.join(format!("{name}.bpk")).is_file()
}

/// Load burnpack parameters from `path` into `net` (an error when the file is missing or its
/// shapes do not fit).
pub fn load_module<M: Module>(net: M, path: &Path) -> Result<M> {
    let rec = ModuleRecord::load(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    net.try_load_record(rec)
        .map_err(|e| anyhow::anyhow!("{}: does not fit this config: {e}", path.display()))
}

/// Save a module's parameters as burnpack, atomically (write, then rename).
pub fn save_module<M: Module + Clone>(net: &M, path: &Path) -> Result<()> {
    let tmp = path.with_extension("bpk.tmp");
    net.clone()
        .into_record()
        .save(&tmp)
        .map_err(|e| anyhow::anyhow!("saving {}: {e}", path.display()))?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Draw a run's loss curve (raw and a 50-step moving average) from its CSV log.
pub fn draw_curve(log: &Path, png: &Path, name: &str) -> Result<()> {
    let text =
        std::fs::read_to_string(log).with_context(|| format!("reading {}", log.display()))?;
    let loss: Vec<f32> = text
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(2)?.parse().ok())
        .collect();
    if loss.len() < 2 {
        return Ok(());
    }
    let (w, h) = (720u32, 360u32);
    let mut c = Canvas::new(w, h, [250, 250, 252]).ok_or_else(|| anyhow::anyhow!("canvas"))?;
    let hi = loss.iter().copied().fold(f32::MIN, f32::max);
    let lo = loss.iter().copied().fold(f32::MAX, f32::min).min(0.0);
    let (x0, y0, x1, y1) = (50.0, 30.0, w as f32 - 10.0, h as f32 - 30.0);
    let pt = |i: usize, v: f32| {
        (
            x0 + (x1 - x0) * i as f32 / (loss.len() - 1) as f32,
            y1 - (y1 - y0) * (v - lo) / (hi - lo).max(1e-9),
        )
    };
    let avg: Vec<f32> = (0..loss.len())
        .map(|i| {
            let a = i.saturating_sub(49);
            loss[a..=i].iter().sum::<f32>() / (i - a + 1) as f32
        })
        .collect();
    c.polyline(&[(x0, y0), (x0, y1), (x1, y1)], [60, 60, 70], 1.0);
    c.polyline(
        &loss
            .iter()
            .enumerate()
            .map(|(i, &v)| pt(i, v))
            .collect::<Vec<_>>(),
        [170, 190, 230],
        1.0,
    );
    c.polyline(
        &avg.iter()
            .enumerate()
            .map(|(i, &v)| pt(i, v))
            .collect::<Vec<_>>(),
        [30, 70, 180],
        2.0,
    );
    let last = avg.last().copied().unwrap_or(0.0);
    c.text(
        x0,
        8.0,
        &format!("{name} loss: max {hi:.3}, last-50 mean {last:.4}"),
        2.0,
        [30, 30, 40],
    );
    c.text(
        x0,
        h as f32 - 22.0,
        &format!("steps 1..{}   y from {lo:.2}", loss.len()),
        2.0,
        [30, 30, 40],
    );
    c.save_png(png)
}

/// The step the checkpoint in run folder `dir` is at (its `state.json`), if it holds one.
pub fn checkpoint_step(dir: &Path) -> Option<u64> {
    std::fs::read_to_string(dir.join("state.json"))
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|v| v["step"].as_u64())
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};
    use burn::tensor::Device;

    /// The step column of a run folder's `log.csv`.
    fn logged_steps(dir: &Path) -> Vec<String> {
        std::fs::read_to_string(dir.join("log.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().to_string())
            .collect()
    }

    #[test]
    fn a_cut_run_resumes_at_its_checkpoint_and_logs_each_step_once() {
        let dir = std::env::temp_dir().join(format!("tograsp-run-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let dev = Device::flex();
        let net = || -> Linear { LinearConfig::new(2, 2).init(&dev) };
        let mut run = Run::open(&dir, "toy", net(), 10, None).unwrap();
        assert_eq!(run.start, 0);
        for step in 1..=5 {
            run.record(step, "t", 1.0 / step as f32).unwrap();
            if step == 3 {
                run.checkpoint(step).unwrap();
            }
        }
        drop(run.finish()); // cut after step 5, last checkpoint at 3
        let mut run = Run::open(&dir, "toy", net(), 10, None).unwrap();
        assert_eq!(run.start, 3);
        run.record(4, "t", 0.25).unwrap();
        drop(run.finish());
        assert_eq!(logged_steps(&dir), ["1", "2", "3", "4"]);
        assert!(has_checkpoint(&dir, "toy"));

        // A state file whose weights are gone is an error, not a fresh start.
        std::fs::remove_file(dir.join("toy.bpk")).unwrap();
        assert!(!has_checkpoint(&dir, "toy"));
        let err = Run::open(&dir, "toy", net(), 10, None)
            .err()
            .expect("an error");
        assert!(err.to_string().contains("does not load"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn train_logs_each_step_checkpoints_on_schedule_and_stops_resumably_on_a_failed_batch() {
        let dir = std::env::temp_dir().join(format!("tograsp-run-train-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let dev = Device::flex();
        let net = || -> Linear { LinearConfig::new(2, 2).init(&dev) };
        let state = || std::fs::read_to_string(dir.join("state.json")).unwrap();
        // The fifth batch cannot be made: the run stops with its error, checkpointed at step 4.
        let make = |step: usize| {
            anyhow::ensure!(step != 4, "no batch for step {step}");
            Ok(step)
        };
        let mut seen = vec![];
        let run = Run::open(&dir, "toy", net(), 7, None).unwrap();
        let Err(err) = run.train(7, 2, &make, |n, _, step, batch| {
            assert_eq!(batch, step, "each step gets its own batch");
            seen.push(step);
            (n, "t", 1.0)
        }) else {
            panic!("the failed batch does not stop the run");
        };
        assert!(err.to_string().contains("no batch for step 4"), "{err}");
        assert_eq!(seen, [0, 1, 2, 3]);
        assert_eq!(state(), r#"{"step":4}"#);

        // Resumed, it trains the steps left, checkpoints at 6 and at the last, and the log holds
        // every step once.
        seen.clear();
        let run = Run::open(&dir, "toy", net(), 7, None).unwrap();
        assert_eq!(run.start, 4);
        run.train(7, 2, &|step| Ok(step), |n, _, step, _| {
            seen.push(step);
            (n, "t", 1.0)
        })
        .unwrap();
        assert_eq!(seen, [4, 5, 6]);
        assert_eq!(state(), r#"{"step":7}"#);
        assert_eq!(logged_steps(&dir), ["1", "2", "3", "4", "5", "6", "7"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_fresh_run_starts_from_its_init_weights_and_a_resumed_one_from_its_checkpoint() {
        let dir = std::env::temp_dir().join(format!("tograsp-run-init-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let dev = Device::flex();
        let net = || -> Linear { LinearConfig::new(2, 2).init(&dev) };
        let weights = |n: &Linear| n.weight.val().into_data().try_to_vec::<f32>().unwrap();
        let shipped = net();
        let init = dir.join("shipped.bpk");
        save_module(&shipped, &init).unwrap();

        let run_dir = dir.join("ft");
        let fresh = net();
        assert_ne!(weights(&fresh), weights(&shipped));
        let run = Run::open(&run_dir, "toy", fresh, 10, Some(&init)).unwrap();
        assert_eq!(run.start, 0);
        assert_eq!(weights(&run.net), weights(&shipped));
        let mut run = run;
        let tuned = net();
        run.net = tuned.clone();
        run.checkpoint(2).unwrap();
        drop(run.finish());

        let run = Run::open(&run_dir, "toy", net(), 10, Some(&init)).unwrap();
        assert_eq!(run.start, 2);
        assert_eq!(
            weights(&run.net),
            weights(&tuned),
            "the checkpoint wins over init"
        );
        drop(run.finish());

        // Init weights of the wrong shape are an error, not a silent fresh start.
        let wide = LinearConfig::new(3, 2).init(&dev);
        save_module(&wide, &init).unwrap();
        let err = Run::open(&dir.join("ft2"), "toy", net(), 10, Some(&init))
            .err()
            .expect("an error");
        assert!(err.to_string().contains("does not fit"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
