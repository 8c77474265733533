//! What a request adds to a model's rigid-body dynamics: external wrenches on its links, and
//! whether joint friction counts.

use glam::DVec3;

use crate::model::Model;

/// Whether τ includes joint friction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionSwitch {
    /// As the model was built (`BuildOptions::friction`, the server's `--friction`).
    #[default]
    ModelDefault,
    /// With the model's friction coefficients, whatever it was built with.
    On,
    /// Rigid bodies only.
    Off,
}

/// A wrench the environment applies to a body, in the body's frame about its origin (after
/// [`Loads::add_link_wrench`] moved it there from the link it was given on).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyWrench {
    /// The body it acts on, by slot: 0 the root (a free-flyer's base), `i + 1` the body of joint `i`.
    pub body: usize,
    /// Force (N).
    pub force: DVec3,
    /// Moment about the body origin (N·m).
    pub moment: DVec3,
}

/// External wrenches and the friction switch of one request, applied to every configuration
/// of it. Inverse dynamics gives the torques that produce q̈ *with* the wrenches acting (a
/// force pushing along a joint's motion lowers its torque: τ = M q̈ + C q̇ + g − Σ Jᵀ w), and
/// forward dynamics the motion under τ and the wrenches, as Pinocchio's `fext` arguments do.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Loads {
    /// Whether joint friction counts.
    pub friction: FrictionSwitch,
    /// Summed per body, in first-given order.
    wrenches: Vec<BodyWrench>,
}

/// [`Loads::NONE`] with a `'static` address, for what must point at loads that outlive a call.
pub static NO_LOADS: Loads = Loads::NONE;

/// A link index outside the model's links.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("link {link} does not exist (the model has {links} links)")]
pub struct UnknownLink {
    /// The index given.
    pub link: usize,
    /// How many links the model has.
    pub links: usize,
}

impl Loads {
    /// Nothing added: the model as built.
    pub const NONE: Loads = Loads {
        friction: FrictionSwitch::ModelDefault,
        wrenches: Vec::new(),
    };

    /// Adds a wrench on link `link` (an index into `Model::link_names`), given in the link's
    /// frame: `force` (N) and `moment` about the link's origin (N·m). A link fixed to the root
    /// passes its wrench to the fixed base: it changes no joint torque and is dropped.
    pub fn add_link_wrench(
        &mut self,
        model: &Model,
        link: usize,
        force: DVec3,
        moment: DVec3,
    ) -> Result<(), UnknownLink> {
        let frame = model.link_frames().get(link).ok_or(UnknownLink {
            link,
            links: model.link_frames().len(),
        })?;
        // A link fixed to the root moves with a free-flyer's base (slot 0); welded to the
        // world, its wrench goes to the world and changes no joint's torque.
        let body = match frame.body {
            Some(joint) => joint + 1,
            None if model.base().is_some() => 0,
            None => return Ok(()),
        };
        let rotation = frame.body_from_link.matrix3;
        let force_in_body = rotation * force;
        let moment_in_body =
            rotation * moment + frame.body_from_link.translation.cross(force_in_body);
        match self.wrenches.iter_mut().find(|w| w.body == body) {
            Some(sum) => {
                sum.force += force_in_body;
                sum.moment += moment_in_body;
            }
            None => self.wrenches.push(BodyWrench {
                body,
                force: force_in_body,
                moment: moment_in_body,
            }),
        }
        Ok(())
    }

    /// Back to [`Loads::NONE`], keeping the wrenches' memory for reuse.
    pub fn clear(&mut self) {
        self.friction = FrictionSwitch::ModelDefault;
        self.wrenches.clear();
    }

    /// The wrenches, one per body at most.
    pub fn wrenches(&self) -> &[BodyWrench] {
        &self.wrenches
    }

    /// Whether τ includes `model`'s joint friction under these loads.
    pub fn applies_friction(&self, model: &Model) -> bool {
        match self.friction {
            FrictionSwitch::ModelDefault => model.has_friction(),
            FrictionSwitch::On => model.gives_friction(),
            FrictionSwitch::Off => false,
        }
    }

    /// Whether these loads add nothing to the model as built.
    pub fn is_none(&self) -> bool {
        self.friction == FrictionSwitch::ModelDefault && self.wrenches.is_empty()
    }
}
