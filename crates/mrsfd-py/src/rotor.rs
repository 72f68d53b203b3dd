//! The multi-DOF rotor (mrsfd_core::rotor) for Python: a shaft model from a dict of elements,
//! discs, bearings and unbalances or from NumPy matrices, and its modal verbs.
//! Keys carry their SI units; unknown and missing keys are refused by name, ranges are the
//! core's to check (docs/theory/multi-dof.md §8).

use crate::convert::Section;
use crate::errors::{boundary, given, invalid, to_py};
use crate::interrupt::{interrupted, interruptible_owned};
use crate::table::from_table;
use mrsfd_core::rotor::response::check_unbalances;
use mrsfd_core::rotor::{
    campbell, critical_speeds_with, damped_modes, unbalance_response, undamped_modes, Matrices,
    Mode, RotorLayout, ShaftModel, Unbalance, Whirl, DOF_PER_NODE,
};
use mrsfd_core::{Cancel, MrsfdError};
use nalgebra::{Complex, DMatrix};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// What part dicts without a serde form need beyond the model's sections: defaults, node
/// numbers and lists of tables ("dampers[1]"): the general rotor's binding (general.rs) reads
/// its damper stations with them.
impl<'py> Section<'py> {
    pub(crate) fn f64_or(&self, key: &str, default: f64) -> PyResult<f64> {
        self.get_opt(key)?
            .map_or(Ok(default), |v| self.number(key, &v))
    }

    pub(crate) fn node(&self) -> PyResult<usize> {
        let v = self.get("node")?;
        v.extract::<usize>().map_err(|_| {
            invalid(
                &self.field("node"),
                &given(&v, "a node number, an integer ≥ 0"),
            )
        })
    }

    /// The tables of a list under `key` (absent: none), each with its path `key[i]`.
    pub(crate) fn list(&self, key: &str) -> PyResult<Vec<Section<'py>>> {
        let Some(v) = self.get_opt(key)? else {
            return Ok(Vec::new());
        };
        let list = v
            .cast::<PyList>()
            .map_err(|_| invalid(&self.field(key), &given(&v, "a list of tables")))?;
        list.iter()
            .enumerate()
            .map(|(i, item)| Section::new(&item, &format!("{}[{i}]", self.field(key))))
            .collect()
    }
}

fn matrix_from(t: &Section<'_>, key: &str) -> PyResult<DMatrix<f64>> {
    let v = t.get(key)?;
    let a: PyReadonlyArray2<'_, f64> = v.extract().map_err(|_| {
        invalid(
            &t.field(key),
            "not a two-dimensional float64 NumPy array (allowed: a square float array)",
        )
    })?;
    let a = a.as_array();
    Ok(DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)]))
}

/// What a rotor dict describes, read and checked item by item but not yet for its support.
pub(crate) enum ShaftParts {
    Layout(RotorLayout),
    Matrices(Matrices),
}

/// A validated shaft model and its unbalances from the rotor dict: either `elements` (with
/// `discs`, `bearings`, an optional default `material`) or `matrices` {m, k, c, g}.
pub(crate) fn shaft_from(obj: &Bound<'_, PyAny>) -> PyResult<(ShaftModel, Vec<Unbalance>)> {
    let (parts, unbalances) = parts_from(obj)?;
    let model = match parts {
        ShaftParts::Layout(layout) => ShaftModel::new(layout).map_err(to_py)?,
        ShaftParts::Matrices(m) => {
            ShaftModel::from_matrices(m.mass, m.stiffness, m.damping, m.gyroscopic)
                .map_err(|e| to_py(e.prefixed("matrices")))?
        }
    };
    Ok((model, unbalances))
}

/// The matrices and unbalances of a rotor dict that need not hold itself (a structure whose
/// support comes from dampers added to it).
pub(crate) fn structure_from(obj: &Bound<'_, PyAny>) -> PyResult<(Matrices, Vec<Unbalance>)> {
    let (parts, unbalances) = parts_from(obj)?;
    let matrices = match parts {
        ShaftParts::Layout(layout) => layout.assemble().map_err(to_py)?,
        ShaftParts::Matrices(m) => m,
    };
    Ok((matrices, unbalances))
}

/// The rotor dict's items, each checked, and its unbalances: the layout's tables through the
/// core's serde form (mrsfd_core::rotor::LayoutTable), or `matrices` read here by hand because
/// they are NumPy arrays, which no serde format reads.
fn parts_from(obj: &Bound<'_, PyAny>) -> PyResult<(ShaftParts, Vec<Unbalance>)> {
    let mut top = Section::new(obj, "rotor")?;
    top.path.clear(); // the keys are named from the top: "bearings[1].node"
    let Some(m) = top.get_opt("matrices")? else {
        let layout: RotorLayout = from_table(obj, "", "rotor")?;
        let unbalances = layout.unbalances.clone();
        return Ok((ShaftParts::Layout(layout), unbalances));
    };
    top_keys(&top)?;
    for key in ["elements", "discs", "bearings", "material"] {
        if top.get_opt(key)?.is_some() {
            return Err(invalid(
                key,
                "not with matrices (allowed: elements, discs, bearings or matrices)",
            ));
        }
    }
    let unbalances: Vec<Unbalance> = match top.get_opt("unbalances")? {
        Some(u) => from_table(&u, "unbalances", "unbalances")?,
        None => Vec::new(),
    };
    let t = Section::new(&m, "matrices")?;
    t.check_keys(&["m", "k", "c", "g"])?;
    let matrices = Matrices::checked(
        matrix_from(&t, "m")?,
        matrix_from(&t, "k")?,
        matrix_from(&t, "c")?,
        matrix_from(&t, "g")?,
    )
    .map_err(|e| to_py(e.prefixed("matrices")))?;
    check_unbalances(&unbalances, matrices.dof_count() / DOF_PER_NODE).map_err(to_py)?;
    Ok((ShaftParts::Matrices(matrices), unbalances))
}

fn top_keys(top: &Section<'_>) -> PyResult<()> {
    top.check_keys(&[
        "elements",
        "discs",
        "bearings",
        "unbalances",
        "material",
        "matrices",
    ])
}

pub(crate) fn real_array<'py>(py: Python<'py>, a: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((a.nrows(), a.ncols()), |(i, j)| a[(i, j)]).into_pyarray(py)
}

fn whirl_name(w: Whirl) -> &'static str {
    match w {
        Whirl::Forward => "forward",
        Whirl::Backward => "backward",
        Whirl::Planar => "planar",
    }
}

/// Modes at each speed as (speeds × count) arrays, NaN (and "") where fewer were found.
fn modes_to<'py>(
    py: Python<'py>,
    rows: &[Vec<Mode>],
    count: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let grid = |f: &dyn Fn(&Mode) -> f64| {
        Array2::from_shape_fn((rows.len(), count), |(i, k)| {
            rows[i].get(k).map_or(f64::NAN, f)
        })
        .into_pyarray(py)
    };
    let out = PyDict::new(py);
    out.set_item("frequency_rad_s", grid(&|m| m.frequency_rad_s))?;
    out.set_item("damping_ratio", grid(&|m| m.damping_ratio))?;
    out.set_item("whirl_ratio", grid(&|m| m.whirl_ratio))?;
    out.set_item("eigenvalue_real", grid(&|m| m.eigenvalue.re))?;
    let whirl: Vec<Vec<&str>> = rows
        .iter()
        .map(|r| {
            (0..count)
                .map(|k| r.get(k).map_or("", |m| whirl_name(m.whirl)))
                .collect()
        })
        .collect();
    out.set_item("whirl", whirl)?;
    Ok(out)
}

/// The assembled (or given) M, K, C, G and the unbalances' node count.
#[pyfunction]
pub fn shaft_matrices<'py>(
    py: Python<'py>,
    rotor: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let (model, _) = shaft_from(rotor)?;
        let m = model.matrices();
        let out = PyDict::new(py);
        out.set_item("m", real_array(py, &m.mass))?;
        out.set_item("k", real_array(py, &m.stiffness))?;
        out.set_item("c", real_array(py, &m.damping))?;
        out.set_item("g", real_array(py, &m.gyroscopic))?;
        Ok(out)
    })
}

/// Undamped natural frequencies at standstill, ascending, rad/s (§9).
#[pyfunction]
pub fn shaft_natural_frequencies(rotor: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    boundary(|| {
        let (model, _) = shaft_from(rotor)?;
        Ok(undamped_modes(model.matrices())
            .map_err(to_py)?
            .frequencies_rad_s)
    })
}

/// The lowest `count` damped modes at each speed (§10, §11), as (speeds × count) arrays.
#[pyfunction]
#[pyo3(signature = (rotor, speeds_rad_s, count=12))]
pub fn shaft_campbell<'py>(
    py: Python<'py>,
    rotor: &Bound<'py, PyAny>,
    speeds_rad_s: Vec<f64>,
    count: usize,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let (model, _) = shaft_from(rotor)?;
        let diagram = if speeds_rad_s.len() == 1 {
            // One speed, any value: damped_modes checks it is finite.
            vec![damped_modes(model.matrices(), speeds_rad_s[0], count).map_err(to_py)?]
        } else {
            campbell(model.matrices(), &speeds_rad_s, count)
                .map_err(to_py)?
                .modes
        };
        modes_to(py, &diagram, count)
    })
}

/// Critical speeds of the lowest `count` forward modes on the grid `speeds_rad_s` (§11).
#[pyfunction]
#[pyo3(signature = (rotor, speeds_rad_s, count=12))]
pub fn shaft_critical_speeds<'py>(
    py: Python<'py>,
    rotor: &Bound<'py, PyAny>,
    speeds_rad_s: Vec<f64>,
    count: usize,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let (model, _) = shaft_from(rotor)?;
        // Hundreds of dense eigenproblems of the whole model: Ctrl-C stops it between two.
        // One of them takes a minute on a 200-element shaft: the worker owns its data, so
        // Ctrl-C need not wait for it.
        let cancel = Cancel::new();
        let (matrices, flag) = (model.matrices().clone(), cancel.clone());
        let run = interruptible_owned(py, &cancel, move || {
            critical_speeds_with(&matrices, &speeds_rad_s, count, &flag)
        })?;
        let found = match run.value {
            None => {
                let message = "interrupted: the critical speeds were not finished".to_string();
                return Err(interrupted(py, run.signal, message, None));
            }
            Some(Err(MrsfdError::Cancelled { .. }) | Ok(_)) if run.signal.is_some() => {
                let message = "interrupted: the critical speeds were not finished".to_string();
                return Err(interrupted(py, run.signal, message, None));
            }
            Some(other) => other.map_err(to_py)?,
        };
        let out = PyDict::new(py);
        let speeds: Vec<f64> = found.iter().map(|c| c.speed_rad_s).collect();
        let modes: Vec<usize> = found.iter().map(|c| c.forward_mode).collect();
        out.set_item("speed_rad_s", speeds.into_pyarray(py))?;
        out.set_item("forward_mode", modes)?;
        Ok(out)
    })
}

/// The steady unbalance response: complex amplitudes, one row per speed, one column per DOF
/// (node by node y, z, θ_y, θ_z), m and rad (§13).
#[pyfunction]
pub fn shaft_unbalance_response<'py>(
    py: Python<'py>,
    rotor: &Bound<'py, PyAny>,
    speeds_rad_s: Vec<f64>,
) -> PyResult<Bound<'py, PyArray2<Complex<f64>>>> {
    boundary(|| {
        let (model, unbalances) = shaft_from(rotor)?;
        let r = unbalance_response(model.matrices(), &unbalances, &speeds_rad_s).map_err(to_py)?;
        let a = &r.amplitudes;
        Ok(Array2::from_shape_fn((a.ncols(), a.nrows()), |(i, j)| a[(j, i)]).into_pyarray(py))
    })
}

/// Register the functions on the `_core` module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(shaft_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(shaft_natural_frequencies, m)?)?;
    m.add_function(wrap_pyfunction!(shaft_campbell, m)?)?;
    m.add_function(wrap_pyfunction!(shaft_critical_speeds, m)?)?;
    m.add_function(wrap_pyfunction!(shaft_unbalance_response, m)?)?;
    Ok(())
}
