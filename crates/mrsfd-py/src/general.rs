//! The general rotor (mrsfd_core::general) for Python: an FE structure with squeeze film
//! dampers at nodes (docs/theory/multi-dof.md §16–§17), assembled (reduced or not), run up
//! one schedule at a time or many in parallel. Keys carry their SI units; unknown and missing
//! keys are refused by name, ranges are the core's to check.

use crate::convert::{current_from, model_from, model_to, speed_from, Section};
use crate::errors::{boundary, exceptions, given, invalid, raise, to_py, INVALID, NAMES};
use crate::interrupt::{cancel_of, interrupted, interruptible, one_run, CancelToken};
use crate::rotor::{real_array, structure_from};
use mrsfd_core::general::{
    run_up, run_up_batch, steady_response_from, AssembledRotor, DamperStation, GeneralCase,
    GeneralInitial, GeneralRun, RotorOnDampers, RunUpOptions, Station,
};
use mrsfd_core::rotor::{check_support, Matrices};
use mrsfd_core::simulate::unbalance_phase_rad;
use mrsfd_core::{Model, MrsfdError};
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

const ROTOR_KEYS: [&str; 6] = [
    "structure",
    "dampers",
    "outputs",
    "gravity_m_per_s2",
    "stiffness_proportional_damping_s",
    "modes",
];
const DAMPER_KEYS: [&str; 5] = [
    "node",
    "cage_spring_stiffness_n_per_m",
    "damper",
    "fluid",
    "current",
];
const OPTION_KEYS: [&str; 16] = [
    "start_time_s",
    "t_end_s",
    "window_s",
    "output",
    "initial",
    "rtol",
    "atol_m",
    "max_steps",
    "record",
    "unbalance_phase_deg",
    "arc_points",
    "edge_points",
    "initial_state",
    "shooting_iterations",
    "feedback_output",
    "feedback_damper",
];

/// An `InvalidInputError` of a part read with the Jeffcott readers ("invalid damper.x: …")
/// renamed to where the part sits ("invalid dampers[1].damper.x: …"); other errors unchanged.
fn renamed(py: Python<'_>, e: PyErr, from: &[&str], to: &str) -> PyErr {
    if !e.is_instance(py, exceptions(py)[INVALID].bind(py).as_any()) {
        return e;
    }
    let message = e.value(py).to_string();
    for part in from {
        for lead in ["invalid ", "unknown key ", "missing "] {
            if let Some(rest) = message.strip_prefix(&format!("{lead}{part}")) {
                return raise(INVALID, format!("{lead}{to}.{part}{rest}"));
            }
        }
    }
    e
}

fn index_from(s: &Section<'_>, key: &str) -> PyResult<usize> {
    let v = s.get(key)?;
    v.extract::<usize>()
        .map_err(|_| invalid(&s.field(key), &given(&v, "an integer ≥ 0")))
}

/// One damper station: its node, cage spring, damper, fluid and optional own schedule.
fn station_from(
    py: Python<'_>,
    d: &Section<'_>,
    article: &Bound<'_, PyDict>,
) -> PyResult<DamperStation> {
    d.check_keys(&DAMPER_KEYS)?;
    let part = PyDict::new(py);
    part.set_item("rotor", article.get_item("rotor")?)?;
    part.set_item("damper", d.get("damper")?)?;
    part.set_item("fluid", d.get("fluid")?)?;
    let model =
        model_from(part.as_any()).map_err(|e| renamed(py, e, &["damper", "fluid"], &d.path))?;
    let current = d
        .get_opt("current")?
        .map(|c| current_from(&c).map_err(|e| renamed(py, e, &["current"], &d.path)))
        .transpose()?;
    Ok(DamperStation {
        node: d.node()?,
        cage_spring_stiffness_n_per_m: d.f64("cage_spring_stiffness_n_per_m")?,
        damper: model.damper,
        fluid: model.fluid,
        current,
    })
}

/// The structure plus the cage springs must hold every rigid-body motion (multi-dof.md §8):
/// the linear verbs with the dampers free need it, and a run-up without it drifts.
fn check_held(rotor: &RotorOnDampers) -> PyResult<()> {
    let mut k = rotor.structure.stiffness.clone();
    let nodes = rotor.node_count();
    for d in rotor.dampers.iter().filter(|d| d.node < nodes) {
        let s = Station::node(d.node);
        k[(s.y, s.y)] += d.cage_spring_stiffness_n_per_m;
        k[(s.z, s.z)] += d.cage_spring_stiffness_n_per_m;
    }
    check_support("structure.k", &k).map_err(|_| {
        to_py(MrsfdError::invalid(
            "structure.k",
            "singular with the dampers' cage springs added: the rotor has no support, a \
             rigid-body motion (translation or tilt) costs no force",
            "bearings or dampers with cage springs at two nodes or more, holding y and z",
        ))
    })
}

/// The rotor dict: {structure, dampers, outputs, gravity_m_per_s2, modes}, checked.
pub(crate) fn rotor_from(obj: &Bound<'_, PyAny>) -> PyResult<RotorOnDampers> {
    let py = obj.py();
    let mut top = Section::new(obj, "rotor")?;
    top.path.clear(); // named from the top: "dampers[0].node"
    top.check_keys(&ROTOR_KEYS)?;
    let (structure, unbalances) = structure_from(&top.get("structure")?)?;
    let article = model_to(py, &Model::article())?;
    let dampers = top
        .list("dampers")?
        .iter()
        .map(|d| station_from(py, d, &article))
        .collect::<PyResult<Vec<_>>>()?;
    let outputs = match top.get_opt("outputs")? {
        Some(v) => v.extract::<Vec<usize>>().map_err(|_| {
            invalid(
                "outputs",
                &given(&v, "a list of node numbers, integers ≥ 0"),
            )
        })?,
        None => Vec::new(),
    };
    let modes = match top.get_opt("modes")? {
        Some(v) => Some(v.extract::<usize>().map_err(|_| {
            invalid(
                "modes",
                &given(&v, "an integer ≥ 0, or None for the full model"),
            )
        })?),
        None => None,
    };
    let rotor = RotorOnDampers {
        structure,
        dampers,
        unbalances,
        outputs,
        gravity_m_per_s2: top.f64_or("gravity_m_per_s2", 9.81)?,
        stiffness_proportional_damping_s: top.f64_or("stiffness_proportional_damping_s", 0.0)?,
        modes,
    };
    if rotor.dampers.is_empty() {
        check_held(&rotor)?; // a free rotor: say so before "no damper"
    }
    rotor.validate().map_err(to_py)?;
    check_held(&rotor)?;
    Ok(rotor)
}

/// The run-up options and the phase shift of every unbalance, rad.
fn options_from(
    obj: Option<&Bound<'_, PyAny>>,
    cancel: Option<PyRef<'_, CancelToken>>,
) -> PyResult<(RunUpOptions, f64)> {
    let mut o = RunUpOptions {
        cancel: cancel_of(cancel),
        ..RunUpOptions::default()
    };
    let mut shift = 0.0;
    let Some(obj) = obj.filter(|v| !v.is_none()) else {
        return Ok((o, shift));
    };
    let s = Section::new(obj, "options")?;
    s.check_keys(&OPTION_KEYS)?;
    if let Some(v) = s.f64_opt("start_time_s")? {
        o.start_time_s = v;
    }
    if let Some(v) = s.f64_opt("t_end_s")? {
        o.t_end_s = v;
    }
    if let Some(v) = s.get_opt("window_s")? {
        let w: (f64, f64) = v
            .extract()
            .map_err(|_| invalid("options.window_s", &given(&v, "[start, end] in s")))?;
        o.window_s = Some(w);
    }
    if s.get_opt("output")?.is_some() {
        o.output = index_from(&s, "output")?;
    }
    if s.get_opt("initial")?.is_some() {
        o.initial = match s.string("initial")?.as_str() {
            "rest" => GeneralInitial::Rest,
            "settled" => GeneralInitial::Settled,
            other => {
                return Err(invalid(
                    "options.initial",
                    &format!("{other:?} (allowed: \"rest\", \"settled\")"),
                ))
            }
        };
    }
    // A state (p, v_m) to start from (a run's `initial_state`: a settled start solved once and
    // shared by many runs); it replaces `initial`.
    if let Some(v) = s.get_opt("initial_state")? {
        let x: Vec<f64> = v.extract().map_err(|_| {
            invalid(
                "options.initial_state",
                &given(&v, "a list of numbers (p, v_m)"),
            )
        })?;
        o.initial = GeneralInitial::State(x.into());
    }
    if let Some(v) = s.f64_opt("rtol")? {
        o.control.rtol = v;
    }
    if let Some(v) = s.f64_opt("atol_m")? {
        o.control.atol_m = v;
    }
    if s.get_opt("feedback_output")?.is_some() {
        o.feedback_output = Some(index_from(&s, "feedback_output")?);
    }
    if s.get_opt("feedback_damper")?.is_some() {
        o.feedback_damper = index_from(&s, "feedback_damper")?;
    }
    if s.get_opt("shooting_iterations")?.is_some() {
        o.shooting.max_iterations = index_from(&s, "shooting_iterations")?;
    }
    if s.get_opt("max_steps")?.is_some() {
        o.control.max_steps = index_from(&s, "max_steps")?;
    }
    if s.get_opt("arc_points")?.is_some() {
        o.quadrature.arc_points = index_from(&s, "arc_points")?;
    }
    if s.get_opt("edge_points")?.is_some() {
        o.quadrature.edge_points = index_from(&s, "edge_points")?;
    }
    if let Some(v) = s.get_opt("record")? {
        o.record = v
            .extract()
            .map_err(|_| invalid("options.record", &given(&v, "true or false")))?;
    }
    if let Some(v) = s.f64_opt("unbalance_phase_deg")? {
        shift = unbalance_phase_rad("options.unbalance_phase_deg", v).map_err(to_py)?;
    }
    Ok((o, shift))
}

/// The assembled rotor with every unbalance turned by `shift`.
fn assembled(rotor: &RotorOnDampers, shift: f64) -> PyResult<AssembledRotor> {
    let mut a = rotor.assemble().map_err(to_py)?;
    for u in &mut a.rotor.unbalances {
        u.phase_rad += shift;
    }
    Ok(a)
}

fn matrices_to<'py>(py: Python<'py>, m: &Matrices) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("m", real_array(py, &m.mass))?;
    out.set_item("k", real_array(py, &m.stiffness))?;
    out.set_item("c", real_array(py, &m.damping))?;
    out.set_item("g", real_array(py, &m.gyroscopic))?;
    Ok(out)
}

fn stations<'py>(
    py: Python<'py>,
    s: impl Iterator<Item = Station>,
) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, s.map(|s| (s.y, s.z)))
}

/// M, K, C, G of a structure dict (the shaft dict of `shaft_matrices`), every item checked
/// but not its support, which its dampers may give.
#[pyfunction]
pub fn general_structure<'py>(
    py: Python<'py>,
    structure: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| matrices_to(py, &structure_from(structure)?.0))
}

/// Check a rotor dict (stations, nodes, support) without assembling it.
#[pyfunction]
pub fn general_validate(rotor: &Bound<'_, PyAny>) -> PyResult<()> {
    boundary(|| rotor_from(rotor).map(|_| ()))
}

/// The reduced (or full) matrices, the transform q = T p, the stations' coordinates in p, and
/// the full structure with the dampers free (cage springs, no film) for the linear verbs.
#[pyfunction]
pub fn general_assemble<'py>(
    py: Python<'py>,
    rotor: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let r = rotor_from(rotor)?;
        let a = r.assemble().map_err(to_py)?;
        let out = matrices_to(py, &a.rotor.matrices)?;
        out.set_item("transform", real_array(py, &a.transform))?;
        out.set_item(
            "interior_frequencies_rad_s",
            a.interior_frequencies_rad_s.clone().into_pyarray(py),
        )?;
        let gravity = a.rotor.gravity.as_ref().map(|g| g.as_slice().to_vec());
        out.set_item(
            "gravity_n",
            gravity
                .unwrap_or_else(|| vec![0.0; a.rotor.dof_count()])
                .into_pyarray(py),
        )?;
        out.set_item(
            "dampers",
            stations(py, a.rotor.dampers.iter().map(|d| d.journal))?,
        )?;
        out.set_item("outputs", stations(py, a.rotor.outputs.iter().copied())?)?;
        out.set_item(
            "unbalances",
            stations(py, a.rotor.unbalances.iter().map(|u| u.at))?,
        )?;
        out.set_item("node_count", r.node_count())?;
        out.set_item("free", matrices_to(py, &r.free_structure())?)?;
        Ok(out)
    })
}

/// A run as a dict: R at the chosen output, every output's maxima, the films, the stats and,
/// if recorded, the histories.
fn run_to<'py>(py: Python<'py>, run: &GeneralRun, wall: f64) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("max_radial_displacement_m", run.max_radial_window.value)?;
    out.set_item("time_of_max_s", run.max_radial_window.time)?;
    out.set_item("max_radial_displacement_run_m", run.max_radial_run.value)?;
    out.set_item("time_of_max_run_s", run.max_radial_run.time)?;
    let values = |e: &[mrsfd_core::simulate::Extremum]| -> (Vec<f64>, Vec<f64>) {
        (
            e.iter().map(|x| x.value).collect(),
            e.iter().map(|x| x.time).collect(),
        )
    };
    let (r, t) = values(&run.outputs_max_radial_window);
    out.set_item("outputs_max_radial_displacement_m", r)?;
    out.set_item("outputs_time_of_max_s", t)?;
    let (r, t) = values(&run.outputs_max_radial_run);
    out.set_item("outputs_max_radial_displacement_run_m", r)?;
    out.set_item("outputs_time_of_max_run_s", t)?;
    let (h, t) = values(&run.min_film_thickness);
    out.set_item("min_film_thickness_m", h)?;
    out.set_item("time_of_min_film_s", t)?;
    out.set_item("window_s", (run.window.0, run.window.1))?;
    out.set_item("start_time_s", run.start_time)?;
    out.set_item(
        "initial_state",
        run.initial_state.as_slice().to_vec().into_pyarray(py),
    )?;
    out.set_item(
        "final_state",
        run.final_state.as_slice().to_vec().into_pyarray(py),
    )?;
    let st = &run.stats;
    out.set_item("steps", st.solver.steps)?;
    out.set_item("rejected_steps", st.solver.rejected_steps)?;
    out.set_item("linear_solver_setups", st.solver.jacobian_evaluations)?;
    out.set_item("jacobian_evaluations", st.jacobian_evaluations)?;
    out.set_item("rhs_evaluations", st.rhs_evaluations)?;
    out.set_item("film_force_evaluations", st.film_force_evaluations)?;
    out.set_item("wall_time_s", wall)?;
    if let Some(h) = &run.history {
        out.set_item("t_s", h.t.clone().into_pyarray(py))?;
        out.set_item("omega_rad_s", h.speed.clone().into_pyarray(py))?;
        let n = h.positions.first().map_or(0, Vec::len);
        let p = Array2::from_shape_fn((h.positions.len(), n), |(i, j)| h.positions[i][j]);
        out.set_item("positions", p.into_pyarray(py))?;
        let outputs = PyList::empty(py);
        for o in &h.outputs {
            let a = Array2::from_shape_fn((o.len(), 2), |(i, j)| o[i][j]);
            outputs.append(a.into_pyarray(py))?;
        }
        out.set_item("outputs_m", outputs)?;
    }
    Ok(out)
}

/// One run-up of the rotor through `speed` with `current` the schedule of every damper that
/// has none of its own (multi-dof.md §16.5). Ctrl-C stops it within one step.
#[pyfunction]
#[pyo3(signature = (rotor, speed, current, options=None, cancel=None))]
pub fn general_run_up<'py>(
    py: Python<'py>,
    rotor: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
    current: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyAny>>,
    cancel: Option<PyRef<'py, CancelToken>>,
) -> PyResult<Bound<'py, PyDict>> {
    boundary(|| {
        let r = rotor_from(rotor)?;
        let (s, c) = (speed_from(speed)?, current_from(current)?);
        let (o, shift) = options_from(options, cancel)?;
        let a = assembled(&r, shift)?;
        let started = std::time::Instant::now();
        let run = interruptible(py, &o.cancel, || run_up(&a.rotor, &s, &c, &o))?;
        let run = one_run(py, run)?;
        run_to(py, &run, started.elapsed().as_secs_f64())
    })
}

/// The exception class name a core error would raise as.
fn kind_of(e: &MrsfdError) -> &'static str {
    NAMES[match e {
        MrsfdError::InvalidInput { .. } => crate::errors::INVALID,
        MrsfdError::Contact { .. } => crate::errors::CONTACT,
        MrsfdError::Cancelled { .. } => crate::errors::INTERRUPTED,
        _ => crate::errors::SOLVER,
    }]
}

fn failure<'py>(py: Python<'py>, message: String, kind: &str) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("error", message)?;
    out.set_item("kind", kind)?;
    Ok(out)
}

/// Many run-ups of one rotor, in parallel: `cases` is a list of (current dict, phase shift in
/// rad added to every unbalance). Each case gets its dict, or {"error", "kind"} if it failed
/// (its current did not convert, the core refused it, the journal touched the ring): a
/// failure is a value here. Ctrl-C raises `Interrupted` with the list in `partial`.
#[pyfunction]
#[pyo3(signature = (rotor, speed, cases, options=None, cancel=None))]
pub fn general_run_batch<'py>(
    py: Python<'py>,
    rotor: &Bound<'py, PyAny>,
    speed: &Bound<'py, PyAny>,
    cases: &Bound<'py, PyList>,
    options: Option<&Bound<'py, PyAny>>,
    cancel: Option<PyRef<'py, CancelToken>>,
) -> PyResult<Bound<'py, PyList>> {
    boundary(|| {
        let r = rotor_from(rotor)?;
        let s = speed_from(speed)?;
        let (o, shift) = options_from(options, cancel)?;
        let a = assembled(&r, shift)?;
        let n = cases.len();
        let mut refused: Vec<Option<PyErr>> = Vec::with_capacity(n);
        let mut good = Vec::with_capacity(n);
        for (i, item) in cases.iter().enumerate() {
            let case = (|| -> PyResult<GeneralCase> {
                let (c, phase): (Bound<'py, PyAny>, f64) = item.extract().map_err(|_| {
                    invalid(
                        &format!("cases[{i}]"),
                        &given(&item, "a pair (current dict, phase shift in rad)"),
                    )
                })?;
                mrsfd_core::error::finite(&format!("cases[{i}][1]"), phase).map_err(to_py)?;
                Ok(GeneralCase {
                    current: current_from(&c)
                        .map_err(|e| renamed(py, e, &["current"], &format!("cases[{i}]")))?,
                    phase_shift_rad: phase,
                })
            })();
            match case {
                Ok(c) => {
                    good.push(c);
                    refused.push(None);
                }
                Err(e) => refused.push(Some(e)),
            }
        }
        let started = std::time::Instant::now();
        let run = interruptible(py, &o.cancel, || run_up_batch(&a.rotor, &s, &good, &o))?;
        let wall = started.elapsed().as_secs_f64();
        let mut computed = run.value.into_iter();
        let out = PyList::empty(py);
        let mut cancelled = 0;
        for refusal in refused {
            let item = match refusal {
                Some(e) => {
                    let kind = e
                        .get_type(py)
                        .name()
                        .map_or_else(|_| "MrsfdError".to_string(), |n| n.to_string());
                    failure(py, e.value(py).to_string(), &kind)?
                }
                None => match computed.next().expect("one result per converted case") {
                    Ok(result) => run_to(py, &result, wall)?,
                    Err(e) => {
                        if matches!(e, MrsfdError::Cancelled { .. }) {
                            cancelled += 1;
                        }
                        failure(py, e.to_string(), kind_of(&e))?
                    }
                },
            };
            out.append(item)?;
        }
        if cancelled > 0 || run.signal.is_some() {
            let message = format!(
                "interrupted: {} of {n} cases finished, {cancelled} cancelled",
                n - cancelled
            );
            return Err(interrupted(py, run.signal, message, Some(out.into_any())));
        }
        Ok(out)
    })
}

/// The nonlinear frequency response (multi-dof.md §18): at each speed, the settled orbit under
/// `current` held at its value at the start time, over one period: a dict per speed with
/// `speed_rad_s`, `outputs_max_radial_displacement_m`, `min_film_thickness_m`,
/// `floquet_multipliers` and `stable` (None from rest), or
/// {"speed_rad_s", "error", "kind"} where it did not settle. Ctrl-C raises `Interrupted`.
#[pyfunction]
#[pyo3(signature = (rotor, speeds_rad_s, current, options=None, cancel=None))]
pub fn general_steady_response<'py>(
    py: Python<'py>,
    rotor: &Bound<'py, PyAny>,
    speeds_rad_s: Vec<f64>,
    current: &Bound<'py, PyAny>,
    options: Option<&Bound<'py, PyAny>>,
    cancel: Option<PyRef<'py, CancelToken>>,
) -> PyResult<Bound<'py, PyList>> {
    boundary(|| {
        let r = rotor_from(rotor)?;
        let c = current_from(current)?;
        let (o, shift) = options_from(options, cancel)?;
        let a = assembled(&r, shift)?;
        for (i, &w) in speeds_rad_s.iter().enumerate() {
            if !(w.is_finite() && w > 0.0 && w <= 1e6) {
                return Err(invalid(
                    &format!("speeds_rad_s[{i}]"),
                    &format!("{w} (allowed: 0 < speed ≤ 1e6 rad/s)"),
                ));
            }
        }
        let run = interruptible(py, &o.cancel, || {
            // initial = "rest": the advice of a settling that fails (issue 18).
            let from_rest = matches!(o.initial, GeneralInitial::Rest);
            steady_response_from(&a.rotor, &speeds_rad_s, &c, &o, from_rest)
        })?;
        let out = PyList::empty(py);
        let mut cancelled = 0;
        for (&w, point) in speeds_rad_s.iter().zip(run.value) {
            let item = match point {
                Ok(orbit) => {
                    let d = PyDict::new(py);
                    d.set_item("speed_rad_s", w)?;
                    d.set_item("stable", orbit.stable())?;
                    d.set_item("outputs_max_radial_displacement_m", orbit.max_radial_m)?;
                    let films: Vec<f64> =
                        orbit.min_film_thickness.iter().map(|e| e.value).collect();
                    d.set_item("min_film_thickness_m", films)?;
                    d.set_item("floquet_multipliers", orbit.floquet_multipliers)?;
                    d
                }
                Err(e) => {
                    if matches!(e, MrsfdError::Cancelled { .. }) {
                        cancelled += 1;
                    }
                    let d = failure(py, e.to_string(), kind_of(&e))?;
                    d.set_item("speed_rad_s", w)?;
                    d
                }
            };
            out.append(item)?;
        }
        if cancelled > 0 || run.signal.is_some() {
            let message = format!(
                "interrupted: {} of {} speeds finished",
                speeds_rad_s.len() - cancelled,
                speeds_rad_s.len()
            );
            return Err(interrupted(py, run.signal, message, Some(out.into_any())));
        }
        Ok(out)
    })
}

/// Register the functions on the `_core` module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(general_structure, m)?)?;
    m.add_function(wrap_pyfunction!(general_validate, m)?)?;
    m.add_function(wrap_pyfunction!(general_assemble, m)?)?;
    m.add_function(wrap_pyfunction!(general_run_up, m)?)?;
    m.add_function(wrap_pyfunction!(general_run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(general_steady_response, m)?)?;
    Ok(())
}
