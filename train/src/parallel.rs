//! Where training runs: one device or several, picked on the command line (`--device flex`,
//! `--device wgpu`, `--device wgpu:0,wgpu:1`), and the data-parallel optimiser step over them.
//!
//! A step's items (views, clouds) are cut into one contiguous shard per device; each device runs
//! the forward and backward pass of its shard on its own fork of the network (burn's
//! `Module::fork`), and burn's multi-device optimiser step (`ModuleOptimizer::step_multi` over
//! `MultiGradientsParams`, what burn-train's multi-device strategy uses) sums the shards'
//! gradients on one device per parameter and updates the network there. Each shard's loss is
//! weighted by its share of the items, so for a loss that is a mean over items the sum is the
//! gradient of the whole batch: two devices take the same step as one (up to float rounding).

use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer, MultiGradientsParams};
use burn::tensor::{Device, Tensor};
use std::fmt;
use std::ops::Range;

/// A device named on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DeviceSpec {
    /// burn's flex backend on the CPU.
    Flex,
    /// burn's wgpu backend: the adapter wgpu prefers (a discrete GPU first; the environment's
    /// `CUBECL_WGPU_DEFAULT_DEVICE` overrides it).
    Wgpu,
    /// burn's wgpu backend on the `n`-th discrete GPU.
    WgpuDiscrete(usize),
    /// burn's wgpu backend on the `n`-th integrated GPU.
    WgpuIntegrated(usize),
    /// burn's wgpu backend on a CPU adapter (a software Vulkan driver such as lavapipe).
    WgpuCpu,
}

/// Why a device list could not be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DeviceError {
    /// The list was empty.
    #[error("no device given (use e.g. `flex`, `wgpu`, `wgpu:0,wgpu:1`)")]
    Empty,
    /// An entry is not a device name.
    #[error(
        "unknown device `{0}` (use `flex`, `wgpu`, `wgpu:N`, `wgpu:integrated:N` or `wgpu:cpu`)"
    )]
    Unknown(String),
    /// wgpu found no such adapter (no GPU, no Vulkan/Metal/DX12 driver, or fewer GPUs than the
    /// index).
    #[error("`{0}` is not available here: {1}")]
    Unavailable(String, String),
    /// A wgpu device was asked of a build without the `wgpu` feature.
    #[error("`{0}` needs the GPU build: `cargo run --release -p tograsp-train --features wgpu --bin tograsp-train -- …`")]
    NoWgpu(String),
}

impl DeviceSpec {
    /// Parse one entry: `flex`, `wgpu`, `wgpu:N`, `wgpu:integrated:N`, `wgpu:cpu`.
    pub fn parse(s: &str) -> Result<Self, DeviceError> {
        let s = s.trim();
        let index = |n: &str| {
            n.parse::<usize>()
                .map_err(|_| DeviceError::Unknown(s.into()))
        };
        match s.split(':').collect::<Vec<_>>().as_slice() {
            ["flex"] => Ok(Self::Flex),
            ["wgpu"] => Ok(Self::Wgpu),
            ["wgpu", "cpu"] => Ok(Self::WgpuCpu),
            ["wgpu", "integrated", n] => Ok(Self::WgpuIntegrated(index(n)?)),
            ["wgpu", n] => Ok(Self::WgpuDiscrete(index(n)?)),
            _ => Err(DeviceError::Unknown(s.into())),
        }
    }

    /// The burn device (without autodiff), or why this build or machine cannot make it. A wgpu
    /// device is opened here (one small tensor), so a missing adapter is an error now rather
    /// than a panic in the first training step.
    pub fn device(&self) -> Result<Device, DeviceError> {
        #[cfg(feature = "wgpu")]
        {
            use burn::tensor::DeviceKind;
            let kind = match self {
                Self::Flex => return Ok(Device::flex()),
                Self::Wgpu => DeviceKind::DefaultDevice,
                Self::WgpuDiscrete(n) => DeviceKind::DiscreteGpu(*n),
                Self::WgpuIntegrated(n) => DeviceKind::IntegratedGpu(*n),
                Self::WgpuCpu => DeviceKind::Cpu,
            };
            let device = Device::wgpu(kind);
            let probe = device.clone();
            // cubecl reports a missing adapter by panicking on first use.
            std::panic::catch_unwind(move || Tensor::<1>::zeros([1], &probe).into_scalar::<f32>())
                .map(|_| device)
                .map_err(|e| {
                    let why = e
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_else(|| "no adapter".into());
                    DeviceError::Unavailable(self.to_string(), why)
                })
        }
        #[cfg(not(feature = "wgpu"))]
        match self {
            Self::Flex => Ok(Device::flex()),
            other => Err(DeviceError::NoWgpu(other.to_string())),
        }
    }
}

impl fmt::Display for DeviceSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Flex => write!(f, "flex"),
            Self::Wgpu => write!(f, "wgpu"),
            Self::WgpuDiscrete(n) => write!(f, "wgpu:{n}"),
            Self::WgpuIntegrated(n) => write!(f, "wgpu:integrated:{n}"),
            Self::WgpuCpu => write!(f, "wgpu:cpu"),
        }
    }
}

/// The devices a run trains on (autodiff enabled); the first holds the network and the
/// optimiser state between steps, and runs evaluation.
#[derive(Debug, Clone)]
pub struct Devices {
    specs: Vec<DeviceSpec>,
    devices: Vec<Device>,
}

impl Devices {
    /// One flex device: how every shipped network was trained.
    pub fn flex() -> Self {
        Self {
            specs: vec![DeviceSpec::Flex],
            devices: vec![Device::flex().autodiff()],
        }
    }

    /// Parse a comma-separated list (`wgpu:0,wgpu:1`); the same name twice is allowed (two
    /// flex "devices" are two worker threads on the CPU).
    pub fn parse(list: &str) -> Result<Self, DeviceError> {
        let specs = list
            .split(',')
            .filter(|s| !s.trim().is_empty())
            .map(DeviceSpec::parse)
            .collect::<Result<Vec<_>, _>>()?;
        if specs.is_empty() {
            return Err(DeviceError::Empty);
        }
        let devices = specs
            .iter()
            .map(|s| s.device().map(Device::autodiff))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { specs, devices })
    }

    /// The device that holds the network between steps.
    pub fn main(&self) -> &Device {
        &self.devices[0]
    }

    /// [`Devices::main`] with its random generator seeded with `seed` first, for building a
    /// fresh network: the same seed gives the same initial weights on every run (burn's
    /// initialisers draw from the backend's generator, which is otherwise seeded at random).
    pub fn main_seeded(&self, seed: u64) -> &Device {
        let d = self.main();
        d.seed(seed);
        d
    }

    /// Number of devices.
    pub fn len(&self) -> usize {
        self.devices.len()
    }

    /// Never true: a list always names one device at least.
    pub fn is_empty(&self) -> bool {
        self.devices.is_empty()
    }

    /// The shards of `n` items: contiguous, sizes differing by one at most, none empty.
    pub fn shards(&self, n: usize) -> Vec<Range<usize>> {
        let d = self.len().min(n).max(1);
        (0..d).map(|k| k * n / d..(k + 1) * n / d).collect()
    }

    /// One optimiser step over a batch of `items` items: `loss(net, range, device)` must be the
    /// mean loss of the items in `range`, computed on `device`. Returns the updated network (on
    /// the main device) and the batch's mean loss.
    pub fn step<M, F>(
        &self,
        net: M,
        optim: &mut ModuleOptimizer,
        lr: f64,
        items: usize,
        loss: F,
    ) -> (M, f32)
    where
        M: Module + Clone + Send,
        F: Fn(&M, Range<usize>, &Device) -> Tensor<1> + Sync,
    {
        let none = Replicas(vec![(); self.len()]);
        self.step_with(net, optim, lr, items, &none, |net, r, device, ()| {
            loss(net, r, device)
        })
    }

    /// `module` (a network that does not train, such as the frozen IEN a ranker reads) on every
    /// device: made once before training, for [`Devices::step_with`].
    pub fn replicate<C: Module>(&self, module: &C) -> Replicas<C> {
        Replicas(
            self.devices
                .iter()
                .map(|d| module.clone().fork(d))
                .collect(),
        )
    }

    /// [`Devices::step`] with a replica per device: the shard on each device gets that device's
    /// copy from `replicas` ([`Devices::replicate`] of these devices).
    pub fn step_with<M, C, F>(
        &self,
        net: M,
        optim: &mut ModuleOptimizer,
        lr: f64,
        items: usize,
        replicas: &Replicas<C>,
        loss: F,
    ) -> (M, f32)
    where
        M: Module + Clone + Send,
        C: Sync,
        F: Fn(&M, Range<usize>, &Device, &C) -> Tensor<1> + Sync,
    {
        let per_device = &replicas.0;
        let shards = self.shards(items);
        if shards.len() == 1 {
            let l = loss(&net, 0..items, self.main(), &per_device[0]);
            let value: f32 = l.clone().into_scalar();
            let grads = GradientsParams::from_grads(l.backward(), &net);
            return (optim.step(lr, net, grads), value);
        }
        let n = items as f32;
        let loss = &loss;
        let results: Vec<(GradientsParams, f32)> = std::thread::scope(|scope| {
            let workers: Vec<_> = shards
                .iter()
                .zip(self.devices.iter().zip(per_device))
                .map(|(range, (device, extra))| {
                    let local = net.clone();
                    let range = range.clone();
                    scope.spawn(move || {
                        let local = local.fork(device);
                        let share = range.len() as f32 / n;
                        let l = loss(&local, range, device, extra).mul_scalar(share);
                        let value: f32 = l.clone().into_scalar();
                        let grads = GradientsParams::from_grads(l.backward(), &local);
                        (grads, value)
                    })
                })
                .collect();
            workers
                .into_iter()
                .map(|w| w.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        });
        let value = results.iter().map(|r| r.1).sum();
        // Every shard's gradients are summed on the main device and the optimiser steps there
        // (burn's `OptimMainDevice`), so the network and Adam's state stay in one place.
        let main = self.main().clone().without_autodiff();
        let grads = MultiGradientsParams {
            grads: results
                .into_iter()
                .map(|(g, _)| (g, main.clone()))
                .collect(),
        };
        (optim.step_multi(lr, net, grads), value)
    }
}

/// One copy of something per device of a [`Devices`], in its order ([`Devices::replicate`]).
#[derive(Debug, Clone)]
pub struct Replicas<C>(Vec<C>);

impl fmt::Display for Devices {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<String> = self.specs.iter().map(|s| s.to_string()).collect();
        write!(f, "{}", names.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_lists_parse_and_bad_names_are_typed_errors() {
        assert_eq!(DeviceSpec::parse("flex"), Ok(DeviceSpec::Flex));
        assert_eq!(DeviceSpec::parse("wgpu:1"), Ok(DeviceSpec::WgpuDiscrete(1)));
        assert_eq!(
            DeviceSpec::parse("wgpu:integrated:0"),
            Ok(DeviceSpec::WgpuIntegrated(0))
        );
        assert_eq!(DeviceSpec::parse("wgpu:cpu"), Ok(DeviceSpec::WgpuCpu));
        for bad in ["cuda", "wgpu:x", "wgpu:-1", "flex:0", ""] {
            assert!(
                matches!(DeviceSpec::parse(bad), Err(DeviceError::Unknown(_))),
                "{bad}"
            );
        }
        assert_eq!(Devices::parse(" , ").unwrap_err(), DeviceError::Empty);
        let two = Devices::parse("flex, flex").unwrap();
        assert_eq!((two.len(), two.to_string()), (2, "flex,flex".to_string()));
        #[cfg(not(feature = "wgpu"))]
        assert!(matches!(
            Devices::parse("flex,wgpu:0"),
            Err(DeviceError::NoWgpu(_))
        ));
    }

    #[test]
    fn shards_cover_the_items_once_and_never_come_empty() {
        let four = Devices::parse("flex,flex,flex,flex").unwrap();
        assert_eq!(four.shards(10), vec![0..2, 2..5, 5..7, 7..10]);
        assert_eq!(four.shards(2), vec![0..1, 1..2]);
        assert_eq!(Devices::flex().shards(8), vec![0..8]);
    }
}
