//! The networks detection runs: their sizes ([`ModelConfig`]), their weights as bytes
//! ([`Weights`]) and the loaded set ([`Models`]), the same natively and in wasm.

use super::DetectError;
use crate::generator::Generator;

use crate::nets::affordance::{AffordanceNet, AffordanceNetConfig};
use crate::nets::cvae::{Cvae, CvaeConfig};
use crate::nets::evaluator::{Evaluator, EvaluatorConfig};
use crate::nets::ien::{Ien, IenConfig};
use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};

/// Which sizes the networks have.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelConfig {
    /// The IEN's sizes.
    pub ien: IenConfig,
    /// The evaluator's sizes.
    pub evaluator: EvaluatorConfig,
    /// The affordance network's sizes.
    pub affordance: AffordanceNetConfig,
    /// Baseline1's conditional VAE's sizes.
    pub cvae: CvaeConfig,
}

impl ModelConfig {
    /// The lite configuration (what tograsp ships).
    pub fn lite() -> Self {
        Self {
            ien: IenConfig::lite(),
            evaluator: EvaluatorConfig::lite(),
            affordance: AffordanceNetConfig::lite(),
            cvae: CvaeConfig::lite(),
        }
    }

    /// The paper's sizes.
    pub fn paper() -> Self {
        Self {
            ien: IenConfig::paper(),
            evaluator: EvaluatorConfig::paper(),
            affordance: AffordanceNetConfig::paper(),
            cvae: CvaeConfig::paper(),
        }
    }
}

/// The loaded networks.
#[derive(Debug)]
pub struct Models {
    /// Their sizes.
    pub config: ModelConfig,
    pub(super) ien: Ien,
    pub(super) evaluator: Evaluator,
    pub(super) affordance: Option<AffordanceNet>,
    pub(super) cvae: Option<Cvae>,
    pub(super) device: Device,
}

fn load<M: Module>(net: M, bytes: Vec<u8>, what: &str) -> Result<M, DetectError> {
    let rec = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
        .map_err(|e| DetectError::Weights(format!("{what}: {e}")))?;
    net.try_load_record(rec)
        .map_err(|e| DetectError::Weights(format!("{what}: {e}")))
}

/// Burnpack weights of the three networks, as training writes them.
#[derive(Debug, Clone, Default)]
pub struct Weights {
    /// The implicit estimation network.
    pub ien: Vec<u8>,
    /// The grasp evaluator.
    pub evaluator: Vec<u8>,
    /// The visual affordance network (none: rank by `S_C` alone).
    pub affordance: Option<Vec<u8>>,
    /// Baseline1's conditional VAE (none: the IEN is the only generator).
    pub cvae: Option<Vec<u8>>,
}

impl Weights {
    /// The shipped lite weights in `dir` (`static/models`): `ien-lite.bpk`, `evaluator-lite.bpk`
    /// and, when present, `affordance-lite.bpk` and `cvae-lite.bpk`. Errors name the file.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_dir(dir: &std::path::Path) -> std::io::Result<Self> {
        let read = |name: &str| {
            let path = dir.join(name);
            std::fs::read(&path)
                .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
        };
        let optional = |name: &str| {
            if dir.join(name).exists() {
                read(name).map(Some)
            } else {
                Ok(None)
            }
        };
        Ok(Self {
            ien: read("ien-lite.bpk")?,
            evaluator: read("evaluator-lite.bpk")?,
            affordance: optional("affordance-lite.bpk")?,
            cvae: optional("cvae-lite.bpk")?,
        })
    }
}

impl Models {
    /// Load burnpack weights on `device`.
    pub fn from_bytes(
        config: ModelConfig,
        weights: Weights,
        device: Device,
    ) -> Result<Self, DetectError> {
        let ien = load(Ien::new(&config.ien, &device), weights.ien, "IEN")?;
        let evaluator = load(
            Evaluator::new(&config.evaluator, &device),
            weights.evaluator,
            "evaluator",
        )?;
        let affordance = match weights.affordance {
            Some(b) => Some(load(
                AffordanceNet::new(&config.affordance, &device),
                b,
                "affordance network",
            )?),
            None => None,
        };
        let cvae = match weights.cvae {
            Some(b) => Some(load(Cvae::new(&config.cvae, &device), b, "VAE")?),
            None => None,
        };
        Ok(Self {
            config,
            ien,
            evaluator,
            affordance,
            cvae,
            device,
        })
    }

    /// Freshly initialised networks of `config`: for benchmarks (cost does not depend on the
    /// weights) and tests of the plumbing; their grasps mean nothing.
    pub fn untrained(config: ModelConfig, device: Device) -> Self {
        Self {
            ien: Ien::new(&config.ien, &device),
            evaluator: Evaluator::new(&config.evaluator, &device),
            affordance: Some(AffordanceNet::new(&config.affordance, &device)),
            cvae: Some(Cvae::new(&config.cvae, &device)),
            config,
            device,
        }
    }

    /// The implicit estimation network.
    pub fn ien(&self) -> &Ien {
        &self.ien
    }

    /// The grasp evaluator.
    pub fn evaluator(&self) -> &Evaluator {
        &self.evaluator
    }

    /// Whether an affordance network is loaded (fine ranking available).
    pub fn has_affordance(&self) -> bool {
        self.affordance.is_some()
    }

    /// The generators that can propose: the IEN always, the VAE when its weights are loaded.
    pub fn generators(&self) -> Vec<Generator> {
        Generator::ALL
            .into_iter()
            .filter(|g| *g == Generator::Ien || self.cvae.is_some())
            .collect()
    }
}
