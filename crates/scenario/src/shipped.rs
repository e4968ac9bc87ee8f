//! The scenarios that ship inside the binary (SPEC S10). Their files live in `scenarios/` at the
//! repository root so that users can copy one to start.

/// A shipped scenario: its name, a one-line description and its TOML text.
#[derive(Clone, Copy, Debug)]
pub struct Shipped {
    /// Name, as given to `wmr run NAME`.
    pub name: &'static str,
    /// What it shows.
    pub summary: &'static str,
    /// The file's text.
    pub text: &'static str,
}

/// Every shipped scenario.
pub const SHIPPED: &[Shipped] = &[
    Shipped {
        name: "paper",
        summary: "the paper's simulation: line reference, one obstacle, ESO-based law (Fig. 5-7)",
        text: include_str!("../../../scenarios/paper.toml"),
    },
    Shipped {
        name: "paper-pd",
        summary: "the paper's simulation under the PD baseline of Table I",
        text: include_str!("../../../scenarios/paper-pd.toml"),
    },
    Shipped {
        name: "paper-mismatch",
        summary: "the paper's world, plant mass and inertia 50 % above the nominal model, disturbance x3",
        text: include_str!("../../../scenarios/paper-mismatch.toml"),
    },
    Shipped {
        name: "paper-traction",
        summary:
            "the paper's world with a 1 N m torque limit and ground friction 1 (MuJoCo comparison, docs/mujoco.md)",
        text: include_str!("../../../scenarios/paper-traction.toml"),
    },
    Shipped {
        name: "table1",
        summary: "Table I: velocity noise 0.005, PD against the ESO law (`wmr compare table1`)",
        text: include_str!("../../../scenarios/table1.toml"),
    },
    Shipped {
        name: "complex",
        summary: "Fig. 8: a sine-wave reference through seven obstacles of mixed shapes, the paper's law",
        text: include_str!("../../../scenarios/complex.toml"),
    },
    Shipped {
        name: "corridor",
        summary: "a corridor between two walls with a box in the way, waypoint reference, the paper's law",
        text: include_str!("../../../scenarios/corridor.toml"),
    },
];

/// The shipped scenario called `name`.
pub fn find(name: &str) -> Option<&'static Shipped> {
    SHIPPED.iter().find(|s| s.name == name)
}

/// The names of all shipped scenarios.
pub fn names() -> Vec<&'static str> {
    SHIPPED.iter().map(|s| s.name).collect()
}
