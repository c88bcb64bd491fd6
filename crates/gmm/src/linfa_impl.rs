//! The EM engine behind linfa's traits, following linfa's own pattern: `GmmParams` is the
//! unchecked hyperparameter set (`ParamGuard`), `ValidFitParams` implements `Fit` on any
//! `DatasetBase` of f64 records and yields the `FitReport`; the model (or the report) predicts the
//! most likely component per row through `PredictInplace`.

use crate::{fit, FitParams, FitReport, GaussianMixture, GmmError};
use linfa::dataset::DatasetBase;
use linfa::traits::{Fit, PredictInplace};
use linfa::ParamGuard;
use ndarray::{Array1, ArrayBase, Data, Ix2};

/// `FitParams` that passed `FitParams::validate`.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidFitParams(FitParams);

/// Unchecked linfa hyperparameters wrapping `FitParams`; checked on `fit` by the `ParamGuard`.
#[derive(Clone, Debug, PartialEq)]
pub struct GmmParams(ValidFitParams);

impl From<FitParams> for GmmParams {
    fn from(params: FitParams) -> Self {
        GmmParams(ValidFitParams(params))
    }
}

impl ValidFitParams {
    /// The EM settings.
    pub fn params(&self) -> &FitParams {
        &self.0
    }
}

impl ParamGuard for GmmParams {
    type Checked = ValidFitParams;
    type Error = GmmError;

    fn check_ref(&self) -> Result<&ValidFitParams, GmmError> {
        self.0 .0.validate()?;
        Ok(&self.0)
    }

    fn check(self) -> Result<ValidFitParams, GmmError> {
        self.check_ref()?;
        Ok(self.0)
    }
}

impl<D: Data<Elem = f64>, T> Fit<ArrayBase<D, Ix2>, T, GmmError> for ValidFitParams {
    type Object = FitReport;

    fn fit(&self, dataset: &DatasetBase<ArrayBase<D, Ix2>, T>) -> Result<FitReport, GmmError> {
        let records = dataset.records().as_standard_layout();
        let data = records.as_slice().expect("standard layout is contiguous");
        fit(data, records.ncols(), &self.0, &mut |_| {})
    }
}

impl<D: Data<Elem = f64>> PredictInplace<ArrayBase<D, Ix2>, Array1<usize>> for GaussianMixture {
    fn predict_inplace(&self, x: &ArrayBase<D, Ix2>, y: &mut Array1<usize>) {
        assert_eq!(x.ncols(), self.dim(), "records have the wrong dimension");
        assert_eq!(x.nrows(), y.len(), "one target per record");
        for (row, label) in x.rows().into_iter().zip(y.iter_mut()) {
            let row = row.to_vec();
            *label = self.most_likely_component(&row);
        }
    }

    fn default_target(&self, x: &ArrayBase<D, Ix2>) -> Array1<usize> {
        Array1::zeros(x.nrows())
    }
}

impl<D: Data<Elem = f64>> PredictInplace<ArrayBase<D, Ix2>, Array1<usize>> for FitReport {
    fn predict_inplace(&self, x: &ArrayBase<D, Ix2>, y: &mut Array1<usize>) {
        self.model.predict_inplace(x, y)
    }

    fn default_target(&self, x: &ArrayBase<D, Ix2>) -> Array1<usize> {
        Array1::zeros(x.nrows())
    }
}
