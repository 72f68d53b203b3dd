//! `mrsfd._core`: converts Python dicts and NumPy arrays to mrsfd-core types and
//! maps core errors to Python exceptions, in one place. No numerics here.

use mrsfd_core::error::MrsfdError;
use mrsfd_core::integrate::Method;
use mrsfd_core::linear::critical_speeds as core_critical_speeds;
use mrsfd_core::model::{Damper, FilmModel, Model, MrFluid, Rotor};
use mrsfd_core::objective::{
    evaluate_batch as core_evaluate_batch, DesignPoint, RampTemplate, RunUpObjective,
};
use mrsfd_core::optimize::{
    Bounds, Evaluation as OptEvaluation, EvolutionMethod, EvolutionOptions, EvolutionStep,
    Executor, NelderMead, NelderMeadOptions, OptimizationResult, Solver, Status as OptStatus,
    Termination,
};
use mrsfd_core::schedule::{CurrentSchedule, SpeedSchedule};
use mrsfd_core::simulate::passage_time as core_passage_time;
use mrsfd_core::simulate::{simulate as core_simulate, Initial, SimulationOptions};
use mrsfd_core::{Film, FilmQuadrature};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyList, PyTuple, PyType};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The exception classes: MrsfdError, InvalidInputError (also a ValueError),
/// ContactError, SolverError. Built with `type()` because a class with two bases
/// cannot be declared with `create_exception!`.
static EXCEPTIONS: PyOnceLock<[Py<PyType>; 4]> = PyOnceLock::new();

fn exceptions(py: Python<'_>) -> &[Py<PyType>; 4] {
    EXCEPTIONS.get_or_init(py, || {
        let make = |name: &str, bases: Bound<'_, PyTuple>, doc: &str| -> Py<PyType> {
            let ns = PyDict::new(py);
            ns.set_item("__module__", "mrsfd._core").unwrap();
            ns.set_item("__doc__", doc).unwrap();
            py.get_type::<PyType>()
                .call1((name, bases, ns))
                .unwrap()
                .cast_into::<PyType>()
                .unwrap()
                .unbind()
        };
        let exception = py.get_type::<pyo3::exceptions::PyException>();
        let value_error = py.get_type::<pyo3::exceptions::PyValueError>();
        let base = make(
            "MrsfdError",
            PyTuple::new(py, [exception]).unwrap(),
            "Base class of mrsfd errors.",
        );
        let b = base.bind(py).clone();
        let invalid = make(
            "InvalidInputError",
            PyTuple::new(py, [b.clone(), value_error]).unwrap(),
            "A model, schedule or option field is out of range.",
        );
        let contact = make(
            "ContactError",
            PyTuple::new(py, [b.clone()]).unwrap(),
            "The journal touched the damper ring (h <= 0).",
        );
        let solver = make(
            "SolverError",
            PyTuple::new(py, [b]).unwrap(),
            "The integrator, the journal solve or the shooting failed.",
        );
        [base, invalid, contact, solver]
    })
}

fn raise(index: usize, msg: String) -> PyErr {
    Python::attach(|py| PyErr::from_type(exceptions(py)[index].bind(py).clone(), msg))
}

fn to_py(e: MrsfdError) -> PyErr {
    let msg = e.to_string();
    match e {
        MrsfdError::InvalidInput { .. } => raise(1, msg),
        MrsfdError::Contact { .. } => raise(2, msg),
        MrsfdError::JournalVelocity { .. }
        | MrsfdError::Solver { .. }
        | MrsfdError::PeriodicOrbit { .. } => raise(3, msg),
    }
}

fn invalid(field: &str, allowed: &str) -> PyErr {
    raise(1, format!("invalid {field}: {allowed}"))
}

/// A dict section with its path, which checks for unknown and missing keys.
struct Section<'py> {
    dict: Bound<'py, PyDict>,
    path: String,
}

impl<'py> Section<'py> {
    fn new(obj: &Bound<'py, PyAny>, path: &str) -> PyResult<Self> {
        let dict = obj
            .cast::<PyDict>()
            .map_err(|_| invalid(path, "expected a table (dict)"))?
            .clone();
        Ok(Section {
            dict,
            path: path.to_string(),
        })
    }

    fn field(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    fn check_keys(&self, allowed: &[&str]) -> PyResult<()> {
        for key in self.dict.keys() {
            let k: String = key.extract()?;
            if !allowed.contains(&k.as_str()) {
                return Err(invalid(
                    &self.field(&k),
                    &format!("unknown key (allowed: {})", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }

    fn get_opt(&self, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        match self.dict.get_item(key)? {
            Some(v) if !v.is_none() => Ok(Some(v)),
            _ => Ok(None),
        }
    }

    fn get(&self, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.get_opt(key)?
            .ok_or_else(|| invalid(&self.field(key), "missing (required)"))
    }

    fn f64(&self, key: &str) -> PyResult<f64> {
        self.get(key)?
            .extract::<f64>()
            .map_err(|_| invalid(&self.field(key), "expected a number"))
    }

    fn f64_opt(&self, key: &str) -> PyResult<Option<f64>> {
        self.get_opt(key)?
            .map(|v| {
                v.extract::<f64>()
                    .map_err(|_| invalid(&self.field(key), "expected a number"))
            })
            .transpose()
    }

    fn string(&self, key: &str) -> PyResult<String> {
        self.get(key)?
            .extract::<String>()
            .map_err(|_| invalid(&self.field(key), "expected a string"))
    }

    fn vec(&self, key: &str) -> PyResult<Vec<f64>> {
        self.get(key)?
            .extract::<Vec<f64>>()
            .map_err(|_| invalid(&self.field(key), "expected a list of numbers"))
    }

    fn sub(&self, key: &str) -> PyResult<Section<'py>> {
        Section::new(&self.get(key)?, &self.field(key))
    }
}

fn model_from(obj: &Bound<'_, PyAny>) -> PyResult<Model> {
    let top = Section::new(obj, "")?;
    top.check_keys(&["rotor", "damper", "fluid"])?;
    let r = top.sub("rotor")?;
    r.check_keys(&[
        "disc_mass_kg",
        "shaft_stiffness_n_per_m",
        "cage_spring_stiffness_n_per_m",
        "external_damping_n_s_per_m",
        "material_damping_time_s",
        "unbalance_eccentricity_m",
        "gravity_m_per_s2",
    ])?;
    let d = top.sub("damper")?;
    d.check_keys(&["gap_diameter_m", "length_m", "clearance_m", "film_model"])?;
    let f = top.sub("fluid")?;
    f.check_keys(&[
        "viscosity_pa_s",
        "core_viscosity_pa_s",
        "yield_stress_coefficient_pa",
        "yield_stress_exponent",
        "relative_permeability",
        "damper_design_parameter",
    ])?;
    let model = Model {
        rotor: Rotor {
            disc_mass_kg: r.f64("disc_mass_kg")?,
            shaft_stiffness_n_per_m: r.f64("shaft_stiffness_n_per_m")?,
            cage_spring_stiffness_n_per_m: r.f64("cage_spring_stiffness_n_per_m")?,
            external_damping_n_s_per_m: r.f64("external_damping_n_s_per_m")?,
            material_damping_time_s: r.f64("material_damping_time_s")?,
            unbalance_eccentricity_m: r.f64("unbalance_eccentricity_m")?,
            gravity_m_per_s2: r.f64("gravity_m_per_s2")?,
        },
        damper: Damper {
            gap_diameter_m: d.f64("gap_diameter_m")?,
            length_m: d.f64("length_m")?,
            clearance_m: d.f64("clearance_m")?,
            film_model: FilmModel::parse(&d.string("film_model")?).map_err(to_py)?,
        },
        fluid: MrFluid {
            viscosity_pa_s: f.f64("viscosity_pa_s")?,
            core_viscosity_pa_s: f.f64("core_viscosity_pa_s")?,
            yield_stress_coefficient_pa: f.f64("yield_stress_coefficient_pa")?,
            yield_stress_exponent: f.f64("yield_stress_exponent")?,
            relative_permeability: f.f64("relative_permeability")?,
            damper_design_parameter: f.f64("damper_design_parameter")?,
        },
    };
    model.validate().map_err(to_py)?;
    Ok(model)
}

fn model_to<'py>(py: Python<'py>, m: &Model) -> PyResult<Bound<'py, PyDict>> {
    let rotor = PyDict::new(py);
    rotor.set_item("disc_mass_kg", m.rotor.disc_mass_kg)?;
    rotor.set_item("shaft_stiffness_n_per_m", m.rotor.shaft_stiffness_n_per_m)?;
    rotor.set_item(
        "cage_spring_stiffness_n_per_m",
        m.rotor.cage_spring_stiffness_n_per_m,
    )?;
    rotor.set_item(
        "external_damping_n_s_per_m",
        m.rotor.external_damping_n_s_per_m,
    )?;
    rotor.set_item("material_damping_time_s", m.rotor.material_damping_time_s)?;
    rotor.set_item("unbalance_eccentricity_m", m.rotor.unbalance_eccentricity_m)?;
    rotor.set_item("gravity_m_per_s2", m.rotor.gravity_m_per_s2)?;
    let damper = PyDict::new(py);
    damper.set_item("gap_diameter_m", m.damper.gap_diameter_m)?;
    damper.set_item("length_m", m.damper.length_m)?;
    damper.set_item("clearance_m", m.damper.clearance_m)?;
    damper.set_item("film_model", m.damper.film_model.name())?;
    let fluid = PyDict::new(py);
    fluid.set_item("viscosity_pa_s", m.fluid.viscosity_pa_s)?;
    fluid.set_item("core_viscosity_pa_s", m.fluid.core_viscosity_pa_s)?;
    fluid.set_item(
        "yield_stress_coefficient_pa",
        m.fluid.yield_stress_coefficient_pa,
    )?;
    fluid.set_item("yield_stress_exponent", m.fluid.yield_stress_exponent)?;
    fluid.set_item("relative_permeability", m.fluid.relative_permeability)?;
    fluid.set_item("damper_design_parameter", m.fluid.damper_design_parameter)?;
    let out = PyDict::new(py);
    out.set_item("rotor", rotor)?;
    out.set_item("damper", damper)?;
    out.set_item("fluid", fluid)?;
    Ok(out)
}

fn speed_from(obj: &Bound<'_, PyAny>) -> PyResult<SpeedSchedule> {
    let s = Section::new(obj, "speed")?;
    let kind = s.string("kind")?;
    let schedule = match kind.as_str() {
        "constant" => {
            s.check_keys(&["kind", "speed_rad_s"])?;
            SpeedSchedule::Constant {
                speed_rad_s: s.f64("speed_rad_s")?,
            }
        }
        "cosine_ramp" => {
            s.check_keys(&["kind", "from_rad_s", "to_rad_s", "start_s", "duration_s"])?;
            SpeedSchedule::CosineRamp {
                from_rad_s: s.f64("from_rad_s")?,
                to_rad_s: s.f64("to_rad_s")?,
                start_s: s.f64("start_s")?,
                duration_s: s.f64("duration_s")?,
            }
        }
        "table" => {
            s.check_keys(&["kind", "time_s", "speed_rad_s"])?;
            SpeedSchedule::Table {
                time_s: s.vec("time_s")?,
                speed_rad_s: s.vec("speed_rad_s")?,
            }
        }
        _ => {
            return Err(invalid(
                "speed.kind",
                &format!("{kind:?} (allowed: \"constant\", \"cosine_ramp\", \"table\")"),
            ))
        }
    };
    schedule.validate().map_err(to_py)?;
    Ok(schedule)
}

fn current_from(obj: &Bound<'_, PyAny>) -> PyResult<CurrentSchedule> {
    let s = Section::new(obj, "current")?;
    let kind = s.string("kind")?;
    let schedule = match kind.as_str() {
        "constant" => {
            s.check_keys(&["kind", "current_a"])?;
            CurrentSchedule::Constant {
                current_a: s.f64("current_a")?,
            }
        }
        "linear_ramp" => {
            s.check_keys(&["kind", "from_a", "to_a", "start_s", "duration_s"])?;
            CurrentSchedule::LinearRamp {
                from_a: s.f64("from_a")?,
                to_a: s.f64("to_a")?,
                start_s: s.f64("start_s")?,
                duration_s: s.f64("duration_s")?,
            }
        }
        "table" => {
            s.check_keys(&["kind", "time_s", "current_a"])?;
            CurrentSchedule::Table {
                time_s: s.vec("time_s")?,
                current_a: s.vec("current_a")?,
            }
        }
        _ => {
            return Err(invalid(
                "current.kind",
                &format!("{kind:?} (allowed: \"constant\", \"linear_ramp\", \"table\")"),
            ))
        }
    };
    schedule.validate().map_err(to_py)?;
    Ok(schedule)
}

fn options_from(obj: Option<&Bound<'_, PyAny>>) -> PyResult<SimulationOptions> {
    let mut o = SimulationOptions::default();
    let Some(obj) = obj else { return Ok(o) };
    if obj.is_none() {
        return Ok(o);
    }
    let s = Section::new(obj, "options")?;
    s.check_keys(&[
        "unbalance_phase_deg",
        "t_end_s",
        "initial",
        "start_time_s",
        "window_s",
        "rtol",
        "atol",
        "method",
        "arc_points",
        "edge_points",
        "record",
        "max_steps",
    ])?;
    if let Some(v) = s.f64_opt("unbalance_phase_deg")? {
        o.unbalance_phase_rad = v.to_radians();
    }
    if let Some(v) = s.f64_opt("t_end_s")? {
        o.t_end_s = v;
    }
    if let Some(v) = s.get_opt("initial")? {
        o.initial = Initial::parse(&v.extract::<String>()?).map_err(to_py)?;
    }
    o.start_time_s = s.f64_opt("start_time_s")?;
    if let Some(v) = s.get_opt("window_s")? {
        let w: Vec<f64> = v
            .extract()
            .map_err(|_| invalid("options.window_s", "expected [start, end] in s"))?;
        if w.len() != 2 {
            return Err(invalid("options.window_s", "expected [start, end] in s"));
        }
        o.window_s = Some((w[0], w[1]));
    }
    if let Some(v) = s.f64_opt("rtol")? {
        o.control.rtol = v;
    }
    if let Some(v) = s.f64_opt("atol")? {
        o.control.atol_m = v;
    }
    if let Some(v) = s.get_opt("method")? {
        o.control.method = Method::parse(&v.extract::<String>()?).map_err(to_py)?;
    }
    let count = |key: &str| -> PyResult<Option<usize>> {
        s.get_opt(key)?
            .map(|v| {
                v.extract::<usize>()
                    .map_err(|_| invalid(&format!("options.{key}"), "expected a positive integer"))
            })
            .transpose()
    };
    if let Some(v) = count("arc_points")? {
        o.quadrature.arc_points = v;
    }
    if let Some(v) = count("edge_points")? {
        o.quadrature.edge_points = v;
    }
    if let Some(v) = count("max_steps")? {
        o.control.max_steps = v;
    }
    if let Some(v) = s.get_opt("record")? {
        o.record = v.extract()?;
    }
    o.validate().map_err(to_py)?;
    Ok(o)
}

#[pyfunction]
fn default_model(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    model_to(py, &Model::article())
}

#[pyfunction]
fn validate_model(model: &Bound<'_, PyAny>) -> PyResult<()> {
    model_from(model).map(|_| ())
}

#[pyfunction]
fn validate_speed(speed: &Bound<'_, PyAny>) -> PyResult<()> {
    speed_from(speed).map(|_| ())
}

#[pyfunction]
fn validate_current(current: &Bound<'_, PyAny>) -> PyResult<()> {
    current_from(current).map(|_| ())
}

#[pyfunction]
#[pyo3(signature = (options=None))]
fn validate_options(options: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
    options_from(options).map(|_| ())
}

#[pyfunction]
fn critical_speeds<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = core_critical_speeds(&model_from(model)?).map_err(to_py)?;
    let out = PyDict::new(py);
    out.set_item("free_rad_s", c.free_rad_s)?;
    out.set_item("locked_rad_s", c.locked_rad_s)?;
    Ok(out)
}

#[pyfunction]
#[pyo3(signature = (model, current_a, position_m, velocity_m_s, arc_points=None, edge_points=None))]
fn film_force<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    current_a: f64,
    position_m: (f64, f64),
    velocity_m_s: (f64, f64),
    arc_points: Option<usize>,
    edge_points: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model_from(model)?;
    for (name, v) in [
        ("current_a", current_a),
        ("position_m[0]", position_m.0),
        ("position_m[1]", position_m.1),
        ("velocity_m_s[0]", velocity_m_s.0),
        ("velocity_m_s[1]", velocity_m_s.1),
    ] {
        mrsfd_core::error::finite(name, v).map_err(to_py)?;
    }
    mrsfd_core::error::non_negative("current_a", current_a).map_err(to_py)?;
    let base = FilmQuadrature::default();
    let film = Film::new(
        &m,
        FilmQuadrature {
            arc_points: arc_points.unwrap_or(base.arc_points),
            edge_points: edge_points.unwrap_or(base.edge_points),
        },
    )
    .map_err(to_py)?
    .ok_or_else(|| invalid("damper.film_model", "has no film (\"none\" or \"rigid\")"))?;
    let f = film
        .force(
            current_a,
            [position_m.0, position_m.1],
            [velocity_m_s.0, velocity_m_s.1],
        )
        .map_err(to_py)?;
    let out = PyDict::new(py);
    out.set_item("force_n", (f.force[0], f.force[1]))?;
    let jac = PyArray2::from_vec2(py, &[f.jacobian[0].to_vec(), f.jacobian[1].to_vec()])?;
    out.set_item("jacobian_n_s_per_m", jac)?;
    let p = &f.position_jacobian;
    let position_jac = PyArray2::from_vec2(py, &[p[0].to_vec(), p[1].to_vec()])?;
    out.set_item("position_jacobian_n_per_m", position_jac)?;
    Ok(out)
}

#[pyfunction]
#[pyo3(signature = (model, speed, current, options=None))]
fn simulate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
    current: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (m, s, c, o) = (
        model_from(model)?,
        speed_from(speed)?,
        current_from(current)?,
        options_from(options)?,
    );
    let started = std::time::Instant::now();
    let sim = py.detach(|| core_simulate(&m, &s, &c, &o)).map_err(to_py)?;
    let wall = started.elapsed().as_secs_f64();
    let out = PyDict::new(py);
    let h = &sim.history;
    let column = |i: usize| -> Vec<f64> { h.state.iter().map(|x| x[i]).collect() };
    let arr = |v: Vec<f64>| -> Bound<'py, PyArray1<f64>> { v.into_pyarray(py) };
    out.set_item("t_s", arr(h.t.clone()))?;
    for (i, name) in ["y_m", "z_m", "vy_m_s", "vz_m_s", "yd_m", "zd_m"]
        .iter()
        .enumerate()
    {
        out.set_item(*name, arr(column(i)))?;
    }
    out.set_item("omega_rad_s", arr(h.speed.clone()))?;
    out.set_item("current_a", arr(h.current.clone()))?;
    out.set_item(
        "radial_m",
        arr(h.state.iter().map(|x| x[0].hypot(x[1])).collect()),
    )?;
    out.set_item("max_radial_displacement_m", sim.max_radial_window.value)?;
    out.set_item("time_of_max_s", sim.max_radial_window.time)?;
    out.set_item("max_radial_displacement_run_m", sim.max_radial_run.value)?;
    out.set_item("time_of_max_run_s", sim.max_radial_run.time)?;
    out.set_item("min_film_thickness_m", sim.min_film_thickness.value)?;
    out.set_item("time_of_min_film_s", sim.min_film_thickness.time)?;
    out.set_item("window_s", PyList::new(py, [sim.window.0, sim.window.1])?)?;
    out.set_item("start_time_s", sim.start_time)?;
    out.set_item("initial_state", arr(sim.initial_state.to_vec()))?;
    out.set_item("final_state", arr(sim.final_state.to_vec()))?;
    let st = &sim.stats;
    out.set_item("steps", st.solver.steps)?;
    out.set_item("rejected_steps", st.solver.rejected_steps)?;
    out.set_item("jacobian_evaluations", st.solver.jacobian_evaluations)?;
    out.set_item("rhs_evaluations", st.rhs_evaluations)?;
    out.set_item("film_force_evaluations", st.film_force_evaluations)?;
    out.set_item("journal_newton_iterations", st.journal_newton_iterations)?;
    out.set_item("periodic_iterations", st.periodic_iterations)?;
    out.set_item("wall_time_s", wall)?;
    Ok(out)
}

/// Status codes of batch points (a failure inside a batch is a value, not an exception).
fn status_of(e: &MrsfdError) -> i64 {
    match e {
        MrsfdError::InvalidInput { .. } => 1,
        MrsfdError::Contact { .. } => 2,
        _ => 3,
    }
}

#[pyfunction]
#[pyo3(signature = (model, speed, ramp, start_s, duration_s, psi_deg, options=None, run_to_end=false))]
#[allow(clippy::too_many_arguments)] // mirrors the Python call: one argument per array
fn evaluate_batch<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
    ramp: (f64, f64),
    start_s: numpy::PyReadonlyArray1<'py, f64>,
    duration_s: numpy::PyReadonlyArray1<'py, f64>,
    psi_deg: numpy::PyReadonlyArray1<'py, f64>,
    options: Option<&Bound<'py, PyAny>>,
    run_to_end: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let (m, s, o) = (
        model_from(model)?,
        speed_from(speed)?,
        options_from(options)?,
    );
    let (t, dt, psi) = (
        start_s.as_slice()?,
        duration_s.as_slice()?,
        psi_deg.as_slice()?,
    );
    if t.len() != dt.len() || t.len() != psi.len() {
        return Err(invalid(
            "points",
            &format!(
                "start_s, duration_s and psi_deg must have one length (got {}, {}, {})",
                t.len(),
                dt.len(),
                psi.len()
            ),
        ));
    }
    let ramp = RampTemplate {
        from_a: ramp.0,
        to_a: ramp.1,
    };
    for (name, v) in [("ramp[0]", ramp.from_a), ("ramp[1]", ramp.to_a)] {
        mrsfd_core::error::non_negative(name, v).map_err(to_py)?;
    }
    let points: Vec<DesignPoint> = (0..t.len())
        .map(|i| DesignPoint {
            start_s: t[i],
            duration_s: dt[i],
            unbalance_phase_rad: psi[i].to_radians(),
        })
        .collect();
    let started = std::time::Instant::now();
    let results = py.detach(|| core_evaluate_batch(&m, &s, ramp, &points, &o, run_to_end));
    let wall = started.elapsed().as_secs_f64();
    let n = results.len();
    let (mut r, mut tm, mut rr, mut hf) = (
        vec![f64::NAN; n],
        vec![f64::NAN; n],
        vec![f64::NAN; n],
        vec![f64::NAN; n],
    );
    let (mut steps, mut status) = (vec![0u64; n], vec![0i64; n]);
    let messages = PyList::empty(py);
    for (i, res) in results.iter().enumerate() {
        match res {
            Ok(e) => {
                r[i] = e.max_radial_window_m;
                tm[i] = e.time_of_max_s;
                rr[i] = e.max_radial_run_m;
                hf[i] = e.min_film_thickness_m;
                steps[i] = e.steps;
                messages.append("")?;
            }
            Err(e) => {
                status[i] = status_of(e);
                messages.append(e.to_string())?;
            }
        }
    }
    let out = PyDict::new(py);
    out.set_item("max_radial_displacement_m", r.into_pyarray(py))?;
    out.set_item("time_of_max_s", tm.into_pyarray(py))?;
    out.set_item("max_radial_displacement_run_m", rr.into_pyarray(py))?;
    out.set_item("min_film_thickness_m", hf.into_pyarray(py))?;
    out.set_item("steps", steps.into_pyarray(py))?;
    out.set_item("status", status.into_pyarray(py))?;
    out.set_item("message", messages)?;
    out.set_item("wall_time_s", wall)?;
    Ok(out)
}

fn point<'py>(py: Python<'py>, e: &OptEvaluation) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, [e.x[0], e.x[1], e.value])
}

fn points<'py>(py: Python<'py>, es: &[OptEvaluation]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for e in es {
        out.append(point(py, e)?)?;
    }
    Ok(out)
}

/// What every optimizer's result reports, whatever its iteration records.
struct Outcome {
    best: Option<OptEvaluation>,
    uncertainty: Option<Vec<f64>>,
    evaluations: usize,
    cache_hits: usize,
    termination: Termination,
    history: Vec<OptEvaluation>,
}

impl<S: Solver> From<OptimizationResult<S>> for Outcome {
    fn from(r: OptimizationResult<S>) -> Self {
        Outcome {
            best: r.best,
            uncertainty: r.uncertainty,
            evaluations: r.evaluations,
            cache_hits: r.cache_hits,
            termination: r.termination,
            history: r.history,
        }
    }
}

fn status_name(e: &OptEvaluation) -> String {
    match &e.status {
        OptStatus::Ok => "ok".into(),
        OptStatus::OutOfBounds => "out of bounds".into(),
        OptStatus::Failed(err) => format!("failed: {err}"),
    }
}

/// Run `solver` on the objective with the GIL released; Ctrl-C (checked between
/// iterations) ends it with its best point so far.
fn run_solver<S>(
    py: Python<'_>,
    objective: &RunUpObjective<'_>,
    solver: S,
    bounds: Bounds,
    max_evaluations: usize,
) -> PyResult<OptimizationResult<S>>
where
    S: Solver + Send,
    S::Record: Send,
{
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    py.detach(|| {
        Executor::new(objective, solver)
            .bounds(bounds)
            .max_evaluations(max_evaluations)
            .cancel(cancel)
            .observer(move |_| {
                if Python::attach(|py| py.check_signals()).is_err() {
                    flag.store(true, Ordering::Relaxed);
                }
            })
            .run()
    })
    .map_err(to_py)
}

/// Run one optimizer on R(T, ΔT) for one phase; returns the plain-data record.
#[allow(clippy::too_many_arguments)] // private helper of `optimize`
fn optimize_one<'py>(
    py: Python<'py>,
    objective: &RunUpObjective<'_>,
    method: &str,
    start: [f64; 2],
    edges: [f64; 2],
    accuracy: f64,
    max_evaluations: usize,
    bounds: Bounds,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let iterations = PyList::empty(py);
    let started = std::time::Instant::now();
    let outcome = match method {
        "evolution" => {
            let solver = EvolutionMethod::new(EvolutionOptions {
                start: start.to_vec(),
                edges: edges.to_vec(),
                accuracy,
            })
            .map_err(to_py)?;
            let r = run_solver(py, objective, solver, bounds, max_evaluations)?;
            for it in &r.iterations {
                let d = PyDict::new(py);
                d.set_item("centre", point(py, &it.centre)?)?;
                d.set_item("corners", points(py, &it.corners)?)?;
                d.set_item("edge_s", it.edges.clone())?;
                d.set_item(
                    "step",
                    match it.step {
                        EvolutionStep::Moved { .. } => "moved",
                        EvolutionStep::Halved => "halved",
                        EvolutionStep::Converged => "converged",
                    },
                )?;
                iterations.append(d)?;
            }
            Outcome::from(r)
        }
        "nelder-mead" => {
            let solver = NelderMead::new(NelderMeadOptions {
                start: start.to_vec(),
                edges: edges.to_vec(),
                accuracy,
                value_tolerance: f64::INFINITY,
            })
            .map_err(to_py)?;
            let r = run_solver(py, objective, solver, bounds, max_evaluations)?;
            for it in &r.iterations {
                let d = PyDict::new(py);
                d.set_item("operation", format!("{:?}", it.operation).to_lowercase())?;
                d.set_item("simplex", points(py, &it.simplex)?)?;
                iterations.append(d)?;
            }
            Outcome::from(r)
        }
        other => {
            return Err(invalid(
                "optimize.method",
                &format!("{other:?} (allowed: \"evolution\", \"nelder-mead\")"),
            ))
        }
    };
    let Outcome {
        best,
        uncertainty,
        evaluations,
        cache_hits,
        termination,
        history,
    } = outcome;
    let best = best.ok_or_else(|| raise(3, "no point could be evaluated".into()))?;
    out.set_item("T_s", best.x[0])?;
    out.set_item("dT_s", best.x[1])?;
    out.set_item("R_m", best.value)?;
    out.set_item("best_status", status_name(&best))?;
    out.set_item("uncertainty_s", uncertainty)?;
    out.set_item("evaluations", evaluations)?;
    out.set_item("cache_hits", cache_hits)?;
    out.set_item("termination", termination.to_string())?;
    out.set_item("iterations", iterations)?;
    let hist = PyList::empty(py);
    for e in &history {
        let row = point(py, e)?;
        row.append(status_name(e))?;
        hist.append(row)?;
    }
    out.set_item("history", hist)?;
    out.set_item("wall_time_s", started.elapsed().as_secs_f64())?;
    Ok(out)
}

#[pyfunction]
#[pyo3(signature = (model, speed, ramp, psi_deg, method="evolution", start=(10.7, 0.4), edges=(0.4, 0.4), accuracy=0.025, options=None, max_evaluations=2000, bounds=None))]
#[allow(clippy::too_many_arguments)] // mirrors the keyword arguments of mrsfd.optimize
fn optimize<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
    ramp: (f64, f64),
    psi_deg: f64,
    method: &str,
    start: (f64, f64),
    edges: (f64, f64),
    accuracy: f64,
    options: Option<&Bound<'py, PyAny>>,
    max_evaluations: usize,
    bounds: Option<((f64, f64), (f64, f64))>,
) -> PyResult<Bound<'py, PyDict>> {
    let (m, s, mut o) = (
        model_from(model)?,
        speed_from(speed)?,
        options_from(options)?,
    );
    // Default design box: the ramp starts within one window length before the window and
    // lasts at most two window lengths (an earlier start means integrating from there).
    let (w0, w1) = o
        .window_s
        .or_else(|| s.ramp_interval())
        .unwrap_or((o.start_time_s.unwrap_or(0.0), o.t_end_s));
    let ((t_lo, dt_lo), (t_hi, dt_hi)) =
        bounds.unwrap_or(((w0 - (w1 - w0), 0.0), (w1, 2.0 * (w1 - w0))));
    let bounds = Bounds::new(vec![t_lo, dt_lo.max(0.0)], vec![t_hi, dt_hi]).map_err(to_py)?;
    mrsfd_core::error::finite("psi_deg", psi_deg).map_err(to_py)?;
    o.unbalance_phase_rad = psi_deg.to_radians();
    let ramp = RampTemplate {
        from_a: ramp.0,
        to_a: ramp.1,
    };
    let objective = py
        .detach(|| RunUpObjective::new(&m, &s, ramp, &o, false))
        .map_err(to_py)?;
    let out = optimize_one(
        py,
        &objective,
        method,
        [start.0, start.1],
        [edges.0, edges.1],
        accuracy,
        max_evaluations,
        bounds,
    )?;
    out.set_item("bounds", ((t_lo, dt_lo.max(0.0)), (t_hi, dt_hi)))?;
    out.set_item("psi_deg", psi_deg)?;
    Ok(out)
}

/// Start of the acceleration for the phase-independent procedure (SPEC §7): the first time
/// ≥ `after_s` at which the disc, on its settled orbit at the initial speed, passes `point_m`.
#[pyfunction]
#[pyo3(signature = (model, speed, current, psi_deg, point_m, after_s, options=None))]
#[allow(clippy::too_many_arguments)] // mirrors the Python call
fn passage_time(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    speed: &Bound<'_, PyAny>,
    current: &Bound<'_, PyAny>,
    psi_deg: f64,
    point_m: (f64, f64),
    after_s: f64,
    options: Option<&Bound<'_, PyAny>>,
) -> PyResult<(f64, f64)> {
    let (m, s, c, mut o) = (
        model_from(model)?,
        speed_from(speed)?,
        current_from(current)?,
        options_from(options)?,
    );
    o.unbalance_phase_rad = psi_deg.to_radians();
    py.detach(|| core_passage_time(&m, &s, &c, &o, [point_m.0, point_m.1], after_s))
        .map_err(to_py)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let names = [
        "MrsfdError",
        "InvalidInputError",
        "ContactError",
        "SolverError",
    ];
    for (name, ty) in names.iter().zip(exceptions(py).iter()) {
        m.add(*name, ty.bind(py))?;
    }
    m.add_function(wrap_pyfunction!(default_model, m)?)?;
    m.add_function(wrap_pyfunction!(validate_model, m)?)?;
    m.add_function(wrap_pyfunction!(validate_speed, m)?)?;
    m.add_function(wrap_pyfunction!(validate_current, m)?)?;
    m.add_function(wrap_pyfunction!(validate_options, m)?)?;
    m.add_function(wrap_pyfunction!(critical_speeds, m)?)?;
    m.add_function(wrap_pyfunction!(film_force, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(passage_time, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
