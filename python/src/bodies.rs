//! `dirloco.Body` and where bodies come from: the nine hand-made robots, robot files (Revolve
//! YAML or this project's JSON), and the body genotype's random bodies, mutations and
//! crossovers (`learn::body`, as `coordinator evolve` makes them).

use crate::errors;
use learn::body::{BodyOperators, Descriptors, Node};
use learn::config::DirectConfig;
use learn::direct::Encoding;
use protocol::{Geometry, Layout};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A robot body: a validated tree of modules (a core, bricks and active hinges), laid out
/// at rest with the paper's coupling rule (the default sim profile's).
#[pyclass(module = "dirloco", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct Body {
    pub(crate) body: protocol::Body,
    pub(crate) layout: Layout,
}

impl Body {
    /// `body` laid out by the default profile; `source` names it in errors.
    pub(crate) fn new(body: protocol::Body) -> PyResult<Body> {
        let layout =
            Layout::for_profile(&body, &protocol::SimProfile::default()).map_err(errors::body)?;
        Ok(Body { body, layout })
    }

    /// The body's direct encoding with the default direct config (a controller's vector).
    pub(crate) fn encoding(&self) -> Encoding {
        Encoding::new(&self.body, &self.layout, &DirectConfig::default())
    }

    fn tree(&self) -> Node {
        Node::of_body(&self.body)
    }

    fn id(&self, index: usize) -> &str {
        &self.body.modules[index].id
    }
}

/// The bounds a body of the genotype must keep. The defaults (33 modules, 16 hinges) are the
/// least that admit all nine hand-made robots, as `coordinator evolve`'s.
#[pyclass(module = "dirloco", frozen, eq, from_py_object)]
#[derive(Clone, Copy, PartialEq)]
pub struct BodyLimits {
    /// At most this many modules, the core included.
    #[pyo3(get)]
    max_modules: usize,
    /// At most this many active hinges (each is one oscillator).
    #[pyo3(get)]
    max_hinges: usize,
}

#[pymethods]
impl BodyLimits {
    /// Limits beyond what the simulator is meant for (100 modules, 48 hinges) raise
    /// ValueError, naming the bound.
    #[new]
    #[pyo3(signature = (max_modules = 33, max_hinges = 16))]
    fn new(max_modules: usize, max_hinges: usize) -> PyResult<BodyLimits> {
        learn::body::BodyLimits { max_modules, max_hinges }
            .validate()
            .map_err(pyo3::exceptions::PyValueError::new_err)?;
        Ok(BodyLimits { max_modules, max_hinges })
    }

    fn __repr__(&self) -> String {
        format!("BodyLimits(max_modules={}, max_hinges={})", self.max_modules, self.max_hinges)
    }
}

/// The body operators of `coordinator evolve` (its defaults) within `limits`, checked.
fn operators(limits: Option<BodyLimits>) -> PyResult<BodyOperators> {
    let limits = limits.unwrap_or(BodyLimits { max_modules: 33, max_hinges: 16 });
    let operators = BodyOperators {
        limits: learn::body::BodyLimits {
            max_modules: limits.max_modules,
            max_hinges: limits.max_hinges,
        },
        ..Default::default()
    };
    operators
        .validate()
        .map_err(|e| errors::BodyError::new_err(format!("the body limits: {e}")))?;
    Ok(operators)
}

/// The body `tree` grows into, named `name`, checked against the operators' limits.
fn grown(tree: &Node, name: &str, operators: &BodyOperators) -> PyResult<Body> {
    tree.check(&operators.limits, &Geometry::default())
        .map_err(|e| errors::BodyError::new_err(format!("{name}: {e}")))?;
    Body::new(tree.to_body(name))
}

#[pymethods]
impl Body {
    /// The robot's name: a built-in name, a file's stem, or what made it.
    #[getter]
    fn name(&self) -> &str {
        &self.body.name
    }

    /// Every module, core first, depth first: a list of dicts with `id`, `type` (Core,
    /// FixedBrick or ActiveHinge), `parent` (its id; None for the core), `parent_slot`,
    /// `slot`, `orientation` (degrees), `path` (from the core, `Core/0:Leg00Joint`),
    /// `position` (x, y, z in metres, robot frame, at rest) and `grid` (its cell from above).
    #[getter]
    fn modules<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.body
            .modules
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let d = PyDict::new(py);
                let at = &self.layout.modules[i];
                d.set_item("id", &m.id)?;
                d.set_item("type", m.kind.to_string())?;
                d.set_item("parent", m.parent.map(|p| self.id(p).to_string()))?;
                d.set_item("parent_slot", m.parent_slot)?;
                d.set_item("slot", m.slot)?;
                d.set_item("orientation", m.orientation_deg)?;
                d.set_item("path", self.body.path_of(i))?;
                d.set_item("position", (at.position[0], at.position[1], at.position[2]))?;
                d.set_item("grid", (at.grid[0], at.grid[1]))?;
                Ok(d)
            })
            .collect()
    }

    /// The active hinges' ids, in the CPG's oscillator order.
    #[getter]
    fn hinges(&self) -> Vec<String> {
        self.body.hinges().into_iter().map(|h| self.id(h).to_string()).collect()
    }

    /// The coupled hinge pairs (ids), by the paper's rule: both hinges are tree neighbours
    /// of one common module (docs/couplings.md).
    #[getter]
    fn couplings(&self) -> Vec<(String, String)> {
        self.layout
            .couplings
            .iter()
            .map(|&(a, b)| (self.id(a).to_string(), self.id(b).to_string()))
            .collect()
    }

    /// Miras et al.'s descriptors, as `coordinator evolve` writes them in bodies.csv:
    /// modules, hinges, limbs, extremities, symmetry, coverage, proportion.
    #[getter]
    fn descriptors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = Descriptors::of(&self.tree(), &self.layout);
        let out = PyDict::new(py);
        out.set_item("modules", d.modules)?;
        out.set_item("hinges", d.hinges)?;
        out.set_item("limbs", d.limbs)?;
        out.set_item("extremities", d.extremities)?;
        out.set_item("symmetry", d.symmetry)?;
        out.set_item("coverage", d.coverage)?;
        out.set_item("proportion", d.proportion)?;
        Ok(out)
    }

    /// The length of this body's controller vector in the direct encoding (the learners'
    /// search space): 5 per hinge and 2 per coupled pair with the default direct config.
    #[getter]
    fn controller_size(&self) -> usize {
        self.encoding().dimension()
    }

    /// The body as a robot file in this project's JSON format (`worker` and `coordinator`
    /// read it as a ROBOT argument).
    fn to_json(&self) -> String {
        protocol::robot_file::to_json(&self.body)
    }

    /// Pickling (multiprocessing, joblib, Ray): a body travels as its JSON and is read back
    /// by `body_from_json`.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let rebuild = py.import("dirloco._dirloco")?.getattr("body_from_json")?;
        Ok((rebuild, (self.to_json(), format!("<pickled {}>", self.body.name))))
    }

    /// Writes `to_json()` to `path` (atomically: a temporary file, then a rename).
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        protocol::files::write_atomic(&path, &self.to_json()).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("writing {}: {e}", path.display()))
        })
    }

    /// A mutant of this body, as `coordinator evolve` makes one: one of its four mutations
    /// (add a small subtree, remove one, swap brick and hinge, rotate by 90°), drawn from
    /// `seed`, retried until the result is a valid body within `limits`. Module ids become
    /// slot paths from the core (`H0`, `B0_1`).
    #[pyo3(signature = (seed, limits = None))]
    fn mutate(&self, seed: u64, limits: Option<BodyLimits>) -> PyResult<Body> {
        let operators = operators(limits)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (tree, _) = operators
            .mutate(&self.tree(), &Geometry::default(), &mut rng)
            .map_err(|e| errors::BodyError::new_err(format!("mutating {}: {e}", self.body.name)))?;
        grown(&tree, &format!("{}_m{seed}", self.body.name), &operators)
    }

    fn __repr__(&self) -> String {
        format!(
            "<dirloco.Body {} ({} modules, {} hinges)>",
            self.body.name,
            self.body.modules.len(),
            self.body.hinges().len()
        )
    }

    fn __len__(&self) -> usize {
        self.body.modules.len()
    }
}

/// One of the nine hand-made robots of the paper: spider9, spider13, spider17, gecko7,
/// gecko12, gecko17, babyA, babyB, babyC.
#[pyfunction]
pub fn robot(name: &str) -> PyResult<Body> {
    match protocol::robot_file::builtin(name) {
        Some(body) => Body::new(body),
        None => Err(errors::BodyError::new_err(format!(
            "no built-in robot `{name}` (built-in robots: {})",
            protocol::robot_file::builtin_names().join(", ")
        ))),
    }
}

/// The names of the nine hand-made robots.
#[pyfunction]
pub fn robots() -> Vec<&'static str> {
    protocol::robot_file::builtin_names()
}

/// A robot file: this project's JSON (`.json`) or a Revolve YAML file (anything else). A
/// built-in name is refused here (use `robot(name)`), so a path is never mistaken for one.
#[pyfunction]
pub fn load_robot(path: std::path::PathBuf) -> PyResult<Body> {
    let text = path.to_string_lossy().into_owned();
    if !path.exists() {
        return Err(errors::BodyError::new_err(format!("{text}: no such file")));
    }
    Body::new(protocol::robot_file::load(&text).map_err(errors::body)?)
}

/// A body from the text of a robot file in this project's JSON format; `name` names it in
/// errors.
#[pyfunction]
#[pyo3(signature = (text, name = "<json>"))]
pub fn body_from_json(text: &str, name: &str) -> PyResult<Body> {
    Body::new(protocol::robot_file::parse(text, name).map_err(errors::body)?)
}

/// A random body, as generation 0 of `coordinator evolve` grows them (and `coordinator
/// random-body --seed` writes them): modules attached at random free slots of the core and
/// its descendants, flat, one module per grid cell, at least one hinge, within `limits`.
#[pyfunction]
#[pyo3(signature = (seed, limits = None))]
pub fn random_body(seed: u64, limits: Option<BodyLimits>) -> PyResult<Body> {
    let operators = operators(limits)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tree = operators
        .random(&Geometry::default(), &mut rng)
        .map_err(|e| errors::BodyError::new_err(format!("a random body from seed {seed}: {e}")))?;
    grown(&tree, &format!("random_s{seed}"), &operators)
}

/// A child of two bodies by subtree crossover, as `coordinator evolve` makes one: a subtree
/// of `first` replaced by one of `second`'s, drawn from `seed`, retried until valid within
/// `limits`.
#[pyfunction]
#[pyo3(signature = (first, second, seed, limits = None))]
pub fn crossover(
    first: &Body,
    second: &Body,
    seed: u64,
    limits: Option<BodyLimits>,
) -> PyResult<Body> {
    let operators = operators(limits)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tree = operators
        .crossover(&first.tree(), &second.tree(), &Geometry::default(), &mut rng)
        .map_err(|e| {
        errors::BodyError::new_err(format!(
            "crossing {} with {}: {e}",
            first.body.name, second.body.name
        ))
    })?;
    grown(&tree, &format!("{}_x_{}_s{seed}", first.body.name, second.body.name), &operators)
}
