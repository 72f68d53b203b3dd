//! The multi-DOF rotor (mrsfd_core::rotor) for Python: a shaft model from a dict of elements,
//! discs, bearings and unbalances or from NumPy matrices, and its modal verbs.
//! Keys carry their SI units; unknown and missing keys are refused by name, ranges are the
//! core's to check (docs/theory/multi-dof.md §8).

use crate::convert::{given, Section};
use crate::errors::{boundary, invalid, to_py};
use mrsfd_core::rotor::response::check_unbalances;
use mrsfd_core::rotor::{
    campbell, critical_speeds, damped_modes, unbalance_response, undamped_modes, Bearing, Disc,
    Material, Matrices, Mode, ShaftElement, ShaftModel, Unbalance, Whirl, DOF_PER_NODE,
};
use nalgebra::{Complex, DMatrix};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// What the shaft's dicts need beyond the model's sections: defaults, node numbers and lists
/// of tables ("bearings[1]").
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

const MATERIAL_KEYS: [&str; 4] = [
    "density_kg_per_m3",
    "youngs_modulus_pa",
    "shear_modulus_pa",
    "poisson_ratio",
];

/// ρ, E and either G or ν (not both).
fn material_from(t: &Section<'_>) -> PyResult<Material> {
    t.check_keys(&MATERIAL_KEYS)?;
    let (rho, e) = (t.f64("density_kg_per_m3")?, t.f64("youngs_modulus_pa")?);
    match (t.get_opt("shear_modulus_pa")?, t.get_opt("poisson_ratio")?) {
        (Some(g), None) => Ok(Material {
            density_kg_per_m3: rho,
            youngs_modulus_pa: e,
            shear_modulus_pa: t.number("shear_modulus_pa", &g)?,
        }),
        (None, Some(nu)) => {
            let nu = t.number("poisson_ratio", &nu)?;
            if !(nu > -1.0 && nu <= 0.5) {
                return Err(invalid(
                    &t.field("poisson_ratio"),
                    &format!("{nu} (allowed: more than -1, at most 0.5)"),
                ));
            }
            Ok(Material::from_poisson(rho, e, nu))
        }
        _ => Err(invalid(
            &t.field("shear_modulus_pa"),
            "give exactly one of shear_modulus_pa and poisson_ratio",
        )),
    }
}

fn unbalances_from(top: &Section<'_>) -> PyResult<Vec<Unbalance>> {
    top.list("unbalances")?
        .iter()
        .map(|u| {
            u.check_keys(&["node", "magnitude_kg_m", "phase_deg"])?;
            let phase_deg = u.f64_or("phase_deg", 0.0)?;
            if !(-1e4..=1e4).contains(&phase_deg) {
                return Err(invalid(
                    &u.field("phase_deg"),
                    &format!("{phase_deg} (allowed: -1e4 to 1e4 deg)"),
                ));
            }
            Ok(Unbalance {
                node: u.node()?,
                magnitude_kg_m: u.f64("magnitude_kg_m")?,
                phase_rad: phase_deg.to_radians(),
            })
        })
        .collect()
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
    Layout(mrsfd_core::rotor::RotorLayout),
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

/// The rotor dict's items, each checked, and its unbalances.
fn parts_from(obj: &Bound<'_, PyAny>) -> PyResult<(ShaftParts, Vec<Unbalance>)> {
    let mut top = Section::new(obj, "rotor")?;
    top.path.clear(); // the keys are named from the top: "bearings[1].node"
    top_keys(&top)?;
    let unbalances = unbalances_from(&top)?;
    if let Some(m) = top.get_opt("matrices")? {
        for key in ["elements", "discs", "bearings", "material"] {
            if top.get_opt(key)?.is_some() {
                return Err(invalid(
                    key,
                    "not with matrices (allowed: elements, discs, bearings or matrices)",
                ));
            }
        }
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
        return Ok((ShaftParts::Matrices(matrices), unbalances));
    }
    let default_material = match top.get_opt("material")? {
        Some(m) => material_from(&Section::new(&m, "material")?)?,
        None => Material::steel(),
    };
    let elements = top
        .list("elements")?
        .iter()
        .map(|e| {
            e.check_keys(&[
                "length_m",
                "outer_diameter_m",
                "inner_diameter_m",
                "material",
            ])?;
            let material = match e.get_opt("material")? {
                Some(m) => material_from(&Section::new(&m, &e.field("material"))?)?,
                None => default_material,
            };
            Ok(ShaftElement {
                length_m: e.f64("length_m")?,
                outer_diameter_m: e.f64("outer_diameter_m")?,
                inner_diameter_m: e.f64_or("inner_diameter_m", 0.0)?,
                material,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let discs = top
        .list("discs")?
        .iter()
        .map(|d| {
            d.check_keys(&[
                "node",
                "mass_kg",
                "polar_inertia_kg_m2",
                "diametral_inertia_kg_m2",
            ])?;
            Ok(Disc {
                node: d.node()?,
                mass_kg: d.f64("mass_kg")?,
                polar_inertia_kg_m2: d.f64_or("polar_inertia_kg_m2", 0.0)?,
                diametral_inertia_kg_m2: d.f64_or("diametral_inertia_kg_m2", 0.0)?,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    const BEARING_KEYS: [&str; 9] = [
        "node",
        "k_yy_n_per_m",
        "k_yz_n_per_m",
        "k_zy_n_per_m",
        "k_zz_n_per_m",
        "c_yy_n_s_per_m",
        "c_yz_n_s_per_m",
        "c_zy_n_s_per_m",
        "c_zz_n_s_per_m",
    ];
    let bearings = top
        .list("bearings")?
        .iter()
        .map(|b| {
            b.check_keys(&BEARING_KEYS)?;
            Ok(Bearing {
                node: b.node()?,
                k_yy_n_per_m: b.f64("k_yy_n_per_m")?,
                k_zz_n_per_m: b.f64("k_zz_n_per_m")?,
                k_yz_n_per_m: b.f64_or("k_yz_n_per_m", 0.0)?,
                k_zy_n_per_m: b.f64_or("k_zy_n_per_m", 0.0)?,
                c_yy_n_s_per_m: b.f64_or("c_yy_n_s_per_m", 0.0)?,
                c_zz_n_s_per_m: b.f64_or("c_zz_n_s_per_m", 0.0)?,
                c_yz_n_s_per_m: b.f64_or("c_yz_n_s_per_m", 0.0)?,
                c_zy_n_s_per_m: b.f64_or("c_zy_n_s_per_m", 0.0)?,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let layout = mrsfd_core::rotor::RotorLayout {
        elements,
        discs,
        bearings,
        unbalances: unbalances.clone(),
    };
    Ok((ShaftParts::Layout(layout), unbalances))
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
        let found = critical_speeds(model.matrices(), &speeds_rad_s, count).map_err(to_py)?;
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
