//! What a request may add to a model's rigid-body dynamics — external wrenches on named links
//! and the joint-friction switch — and payloads fixed to a link at run time.

use torqued_shared::protocol::{
    Operation, FRICTION_MODEL_DEFAULT, FRICTION_OFF, FRICTION_ON, PAYLOAD_VALUES, WRENCH_VALUES,
};

use torqued_shared::catalog::CatalogModel;

use crate::error::ClientError;
use crate::model::ModelHandle;
use crate::ports::RequestUninit;

/// Whether τ includes the model file's joint friction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Friction {
    /// As the server was started (`--friction`).
    #[default]
    ServerDefault,
    /// With friction.
    On,
    /// Rigid bodies only.
    Off,
}

/// A wrench the environment applies to a link: force (N) and moment about the link's origin
/// (N·m), both in the link's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Wrench {
    /// The link's name (one of the catalog's `links`).
    pub link: String,
    /// Force, N.
    pub force: [f64; 3],
    /// Moment about the link origin, N·m.
    pub moment: [f64; 3],
}

/// External wrenches and the friction switch for a call (inverse dynamics, nonlinear effects,
/// forward dynamics). Inverse dynamics gives the torques that produce q̈ while the wrenches act
/// (a push along a joint's motion lowers its torque), forward dynamics the motion under τ and
/// the wrenches.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Loads {
    /// Joint friction.
    pub friction: Friction,
    /// Wrenches; several on one link add up.
    pub wrenches: Vec<Wrench>,
}

/// Mass properties of a payload fixed to a link (a tool, a grasped object).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: [f64; 3],
    /// Inertia about the centre of mass in the link's axes, kg·m²: ixx, ixy, ixz, iyy, iyz, izz.
    pub inertia: [f64; 6],
}

impl Loads {
    /// The header's friction code.
    pub(crate) fn friction_code(&self) -> u32 {
        match self.friction {
            Friction::ServerDefault => FRICTION_MODEL_DEFAULT,
            Friction::Off => FRICTION_OFF,
            Friction::On => FRICTION_ON,
        }
    }
}

/// The index of `link` in the `links` of the model `info` describes; an unknown name is an
/// error that lists them.
pub fn link_index(info: &CatalogModel, link: &str) -> Result<usize, ClientError> {
    info.links
        .iter()
        .position(|l| l == link)
        .ok_or_else(|| ClientError::UnknownLink {
            model: info.name.clone(),
            link: link.to_string(),
            links: info.links.join(", "),
        })
}

impl ModelHandle {
    /// The index of a link in the catalog's `links`.
    pub fn link_index(&self, link: &str) -> Result<usize, ClientError> {
        link_index(&self.info, link)
    }

    /// Loans a request for `count` configurations of `configs_len` values in all, followed by
    /// the wire form of `loads`' wrenches ([`WRENCH_VALUES`] each), which are written here, as
    /// are the header's friction switch and wrench count. Every value from `configs_len` on is
    /// initialised when this returns; the configurations are the caller's to write. Links are
    /// checked before anything is loaned.
    pub(crate) fn loan_with_loads(
        &self,
        operation: Operation,
        count: usize,
        configs_len: usize,
        loads: Option<&Loads>,
    ) -> Result<RequestUninit, ClientError> {
        let wrenches = loads.map_or(&[][..], |l| &l.wrenches[..]);
        for wrench in wrenches {
            self.link_index(&wrench.link)?;
        }
        let len = configs_len + wrenches.len() * WRENCH_VALUES;
        let mut request = self.loan(operation, count, len)?;
        if request.payload_mut().len() != len {
            return Err(ClientError::Transport(format!(
                "loaned {} values for a request of {len}",
                request.payload_mut().len()
            )));
        }
        if let Some(loads) = loads {
            let header = request.user_header_mut();
            header.friction = loads.friction_code();
            header.wrench_count = wrenches.len() as u32;
        }
        let tail = &mut request.payload_mut()[configs_len..];
        for (slots, wrench) in tail.chunks_exact_mut(WRENCH_VALUES).zip(wrenches) {
            let link = self.link_index(&wrench.link)?;
            let values = [link as f64]
                .into_iter()
                .chain(wrench.force)
                .chain(wrench.moment);
            for (slot, value) in slots.iter_mut().zip(values) {
                slot.write(value);
            }
        }
        Ok(request)
    }

    /// [`ModelHandle::inverse_dynamics`] with external wrenches and the friction switch.
    pub fn inverse_dynamics_with(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        loads: &Loads,
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single_loaded(
            Operation::InverseDynamics,
            &[("q", q), ("qd", qd), ("qdd", qdd)],
            Some(loads),
            ("tau", tau),
        )
    }

    /// [`ModelHandle::nonlinear_effects`] with external wrenches and the friction switch.
    pub fn nonlinear_effects_with(
        &self,
        q: &[f64],
        qd: &[f64],
        loads: &Loads,
        tau: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single_loaded(
            Operation::NonlinearEffects,
            &[("q", q), ("qd", qd)],
            Some(loads),
            ("tau", tau),
        )
    }

    /// [`ModelHandle::forward_dynamics`] with external wrenches and the friction switch.
    pub fn forward_dynamics_with(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        loads: &Loads,
        qdd: &mut [f64],
    ) -> Result<(), ClientError> {
        self.single_loaded(
            Operation::ForwardDynamics,
            &[("q", q), ("qd", qd), ("tau", tau)],
            Some(loads),
            ("qdd", qdd),
        )
    }

    /// Fixes `payload` to `link` (replacing the payload the link had) for this handle's
    /// requests from the next one on; no other handle's answers change (unless the server runs
    /// with `--shared-payloads`, where the change is every client's). Returns the version of
    /// the model this handle's later answers carry ([`ModelHandle::model_version`]), one more
    /// than before. The server refuses implausible payloads (`Status::InvalidPayload`, the
    /// message naming the bound): mass not positive or above 100 × the model's mass (at most
    /// 10,000 kg), centre of mass beyond 10 m of the link's origin, a non-physical inertia;
    /// values that are not finite are `Status::NonFiniteInput`. The payload lasts as long as
    /// the handle: a server restarted on the instance gets it again from the handle, with the
    /// handle's other payloads, before the handle's next request (a refusal then is that
    /// request's error).
    pub fn set_payload(&self, link: &str, payload: Payload) -> Result<u32, ClientError> {
        let mut values = [0.0; PAYLOAD_VALUES];
        values[0] = self.link_index(link)? as f64;
        values[1] = payload.mass;
        values[2..5].copy_from_slice(&payload.com);
        values[5..].copy_from_slice(&payload.inertia);
        let version = self.send_payload(&values)?;
        self.remember_payload(values);
        Ok(version)
    }

    /// Removes the payload of `link` (for this handle, as [`ModelHandle::set_payload`]); returns
    /// the model's new version.
    pub fn clear_payload(&self, link: &str) -> Result<u32, ClientError> {
        let mut values = [0.0; PAYLOAD_VALUES];
        values[0] = self.link_index(link)? as f64;
        let version = self.send_payload(&values)?;
        self.remember_payload(values);
        Ok(version)
    }

    /// Keeps a set-payload request that the server accepted, replacing what the handle kept
    /// for the same link (a clear, mass 0, removes it).
    fn remember_payload(&self, values: [f64; PAYLOAD_VALUES]) {
        let mut kept = self.own_payloads.borrow_mut();
        kept.retain(|kept| kept[0] != values[0]);
        if values[1] != 0.0 {
            kept.push(values);
        }
    }
}
