//! Weight averaging: the element-wise mean of several copies of one network, such as the steps
//! of one run (stochastic weight averaging, Izmailov et al. 2018, without its cyclic schedule).
//! A run whose loss has flattened wanders along the floor of its basin, and what a single step
//! does off the training distribution (the real captures) swings with where it stopped; the
//! mean of several steps sits nearer the basin's middle.
//!
//! Every float parameter is averaged, visited in the module's own order; the networks hold no
//! running statistics (no batch norm), so nothing else needs recomputing.

use anyhow::{ensure, Context, Result};
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::{Tensor, TensorData};

/// Every float parameter of `m`, flattened, in visiting order, with its shape.
fn float_params<M: Module>(m: &M) -> Result<Vec<(Vec<usize>, Vec<f32>)>> {
    struct Collect(Vec<(Vec<usize>, Vec<f32>)>, Option<String>);
    impl ModuleVisitor for Collect {
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            let t = p.val();
            let shape = t.dims().to_vec();
            match t.into_data().try_to_vec::<f32>() {
                Ok(v) => self.0.push((shape, v)),
                Err(e) => self.1 = Some(format!("{e:?}")),
            }
        }
    }
    let mut c = Collect(Vec::new(), None);
    m.visit(&mut c);
    if let Some(e) = c.1 {
        anyhow::bail!("a parameter could not be read as f32: {e}");
    }
    Ok(c.0)
}

/// The element-wise mean of `nets` (at least one, all of one architecture): the first net with
/// each float parameter replaced by the mean of that parameter over all of them.
pub fn average<M: Module>(mut nets: Vec<M>) -> Result<M> {
    ensure!(!nets.is_empty(), "nothing to average");
    let first = nets.remove(0);
    let mut sums = float_params(&first)?;
    for (k, net) in nets.iter().enumerate() {
        let params = float_params(net)?;
        ensure!(
            params.len() == sums.len(),
            "network {} has {} parameters, the first {}",
            k + 2,
            params.len(),
            sums.len()
        );
        for (i, ((shape, v), (want, sum))) in params.iter().zip(&mut sums).enumerate() {
            ensure!(
                shape == want,
                "parameter {i} of network {} is {shape:?}, the first's {want:?}",
                k + 2
            );
            sum.iter_mut().zip(v).for_each(|(s, x)| *s += x);
        }
    }
    let n = (nets.len() + 1) as f32;
    struct Replace(std::vec::IntoIter<(Vec<usize>, Vec<f32>)>, f32);
    impl ModuleMapper for Replace {
        fn map_float<const D: usize>(&mut self, p: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let Some((shape, sum)) = self.0.next() else {
                return p;
            };
            let n = self.1;
            p.map(|t| {
                let mean: Vec<f32> = sum.iter().map(|s| s / n).collect();
                Tensor::from_data(TensorData::new(mean, shape), &t.device())
            })
        }
    }
    let mut replace = Replace(sums.into_iter(), n);
    let out = first.map(&mut replace);
    ensure!(
        replace.0.next().is_none(),
        "the network took fewer parameters than it gave"
    );
    Ok(out)
}

/// [`average`] of the networks saved in `files`, each loaded into a copy of `net`.
pub fn average_files<M: Module + Clone>(net: M, files: &[std::path::PathBuf]) -> Result<M> {
    let nets = files
        .iter()
        .map(|f| {
            crate::run::load_module(net.clone(), f).with_context(|| format!("{}", f.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    average(nets)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};
    use burn::tensor::Device;

    #[test]
    fn the_average_is_the_element_wise_mean_and_refuses_other_shapes() {
        let device = Device::flex();
        let a: Linear = LinearConfig::new(3, 2).init(&device);
        let b: Linear = LinearConfig::new(3, 2).init(&device);
        let c: Linear = LinearConfig::new(3, 2).init(&device);
        let flat = |m: &Linear| -> Vec<f32> {
            float_params(m)
                .unwrap()
                .into_iter()
                .flat_map(|(_, v)| v)
                .collect()
        };
        let (fa, fb, fc) = (flat(&a), flat(&b), flat(&c));
        assert_ne!(fa, fb, "fresh networks differ");
        let mean = flat(&average(vec![a.clone(), b, c]).unwrap());
        assert_eq!(mean.len(), fa.len());
        for i in 0..fa.len() {
            let want = (fa[i] + fb[i] + fc[i]) / 3.0;
            assert!((mean[i] - want).abs() < 1e-6, "{i}: {} vs {want}", mean[i]);
        }
        // One network is its own average.
        assert_eq!(flat(&average(vec![a.clone()]).unwrap()), fa);
        let wide: Linear = LinearConfig::new(4, 2).init(&device);
        assert!(average(vec![a, wide]).is_err());
        assert!(average(Vec::<Linear>::new()).is_err());
    }
}
