//! Kinematics over the server: where links are in the world, their frame Jacobians, and the
//! centre of mass with its Jacobian (Pinocchio's conventions: see [`Reference`]).

use torqued_shared::protocol::{
    Operation, REFERENCE_LOCAL, REFERENCE_LOCAL_WORLD_ALIGNED, REFERENCE_WORLD,
};

use crate::batch::BatchRequest;
use crate::error::{transport, ClientError};
use crate::model::ModelHandle;
use crate::ports::RequestUninit;
use crate::shm_space::check_room;

/// The frame a Jacobian expresses a link's velocity in (Pinocchio's `ReferenceFrame`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reference {
    /// World axes, at the point of the link that coincides with the world origin.
    World,
    /// The link's own axes, at its origin.
    Local,
    /// World axes, at the link's origin: what most controllers call the end-effector Jacobian.
    #[default]
    LocalWorldAligned,
}

impl Reference {
    /// Its code in a request header.
    pub fn code(self) -> u32 {
        match self {
            Reference::World => REFERENCE_WORLD,
            Reference::Local => REFERENCE_LOCAL,
            Reference::LocalWorldAligned => REFERENCE_LOCAL_WORLD_ALIGNED,
        }
    }

    /// `world`, `local` or `local-world-aligned`.
    pub fn name(self) -> &'static str {
        match self {
            Reference::World => "world",
            Reference::Local => "local",
            Reference::LocalWorldAligned => "local-world-aligned",
        }
    }
}

impl std::str::FromStr for Reference {
    type Err = String;

    fn from_str(text: &str) -> Result<Reference, String> {
        [
            Reference::World,
            Reference::Local,
            Reference::LocalWorldAligned,
        ]
        .into_iter()
        .find(|r| r.name() == text)
        .ok_or_else(|| {
            format!("unknown reference frame '{text}' (world, local or local-world-aligned)")
        })
    }
}

/// A link's placement in the world: world_from_link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// The rotation, row-major: the link's axes are its columns.
    pub rotation: [f64; 9],
    /// The link origin in the world (m).
    pub translation: [f64; 3],
}

impl Placement {
    /// The placement of a frames answer's 12 values (R row-major, then p).
    pub(crate) fn from_values(values: &[f64; 12]) -> Placement {
        let mut placement = Placement {
            rotation: [0.0; 9],
            translation: [0.0; 3],
        };
        placement.rotation.copy_from_slice(&values[..9]);
        placement.translation.copy_from_slice(&values[9..]);
        placement
    }
}

/// Checks the outputs of a centre-of-mass call: 3 values, and 3 × dof for its Jacobian.
pub(crate) fn check_com_lengths(
    info: &torqued_shared::CatalogModel,
    com: &[f64],
    jacobian: &[f64],
) -> Result<(), ClientError> {
    for (field, got, expected) in [
        ("com", com.len(), 3),
        ("Jcom", jacobian.len(), 3 * info.dof),
    ] {
        if got != expected {
            return Err(ClientError::WrongLength {
                model: info.name.clone(),
                field,
                expected,
                got,
            });
        }
    }
    Ok(())
}

/// What a kinematics request asks for, with link names resolved to the catalog's indices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum KinematicsQuery {
    /// Placements of these links (12 values each per configuration: R row-major, p).
    Frames(Vec<usize>),
    /// One link's frame Jacobian (6 × dof row-major per configuration).
    Jacobian {
        /// Index in the catalog's `links`.
        link: usize,
        /// The frame of the velocity.
        reference: Reference,
    },
    /// The centre of mass (3 values) and its Jacobian (3 × dof) per configuration.
    CenterOfMass,
}

impl KinematicsQuery {
    pub(crate) fn operation(&self) -> Operation {
        match self {
            KinematicsQuery::Frames(_) => Operation::Frames,
            KinematicsQuery::Jacobian { .. } => Operation::Jacobian,
            KinematicsQuery::CenterOfMass => Operation::CenterOfMass,
        }
    }

    pub(crate) fn links(&self) -> &[usize] {
        match self {
            KinematicsQuery::Frames(links) => links,
            KinematicsQuery::Jacobian { link, .. } => std::slice::from_ref(link),
            KinematicsQuery::CenterOfMass => &[],
        }
    }

    /// Result values per configuration for a model of `dof` degrees of freedom.
    pub fn output_stride(&self, dof: usize) -> usize {
        self.operation().output_stride_for(dof, self.links().len())
    }
}

impl ModelHandle {
    /// The query for frames of these links (names of the catalog's `links`; unknown names are
    /// an error that lists them).
    pub fn frames_query(&self, links: &[&str]) -> Result<KinematicsQuery, ClientError> {
        links
            .iter()
            .map(|l| self.link_index(l))
            .collect::<Result<_, _>>()
            .map(KinematicsQuery::Frames)
    }

    /// The query for the frame Jacobian of `link` in `reference`.
    pub fn jacobian_query(
        &self,
        link: &str,
        reference: Reference,
    ) -> Result<KinematicsQuery, ClientError> {
        Ok(KinematicsQuery::Jacobian {
            link: self.link_index(link)?,
            reference,
        })
    }

    /// `query` at one configuration q (nq values) into `out` (`query.output_stride(dof)`
    /// values).
    pub fn kinematics(
        &self,
        query: &KinematicsQuery,
        q: &[f64],
        out: &mut [f64],
    ) -> Result<(), ClientError> {
        self.check_q(q.len())?;
        let out_len = query.output_stride(self.dof());
        if out.len() != out_len {
            return Err(ClientError::WrongLength {
                model: self.name().to_string(),
                field: "out",
                expected: out_len,
                got: out.len(),
            });
        }
        let mut request = self.loan_kinematics(query, 1)?;
        for (slot, &value) in request.payload_mut().iter_mut().zip(q) {
            slot.write(value);
        }
        // SAFETY: the payload holds q.len() = nq configuration values, just written, then the
        // links, which `loan_kinematics` wrote.
        let request = unsafe { request.assume_init() };
        let pending = request.send().map_err(|e| transport("send", e))?;
        self.wake_server();
        let response = self.answer_of(&pending)?;
        let answer = response.payload();
        if answer.len() != out_len {
            return Err(ClientError::Transport(format!(
                "an ok answer of {} values for {out_len}",
                answer.len()
            )));
        }
        out.copy_from_slice(answer);
        Ok(())
    }

    /// world_from_link of `link` at q.
    pub fn frame_placement(&self, q: &[f64], link: &str) -> Result<Placement, ClientError> {
        let query = KinematicsQuery::Frames(vec![self.link_index(link)?]);
        let mut out = [0.0; 12];
        self.kinematics(&query, q, &mut out)?;
        Ok(Placement::from_values(&out))
    }

    /// The 6 × dof frame Jacobian of `link` at q in `reference`, row-major into `jacobian`
    /// (rows: linear velocity, m/s, then angular, rad/s, per unit of q̇).
    pub fn jacobian(
        &self,
        q: &[f64],
        link: &str,
        reference: Reference,
        jacobian: &mut [f64],
    ) -> Result<(), ClientError> {
        let query = self.jacobian_query(link, reference)?;
        self.kinematics(&query, q, jacobian)
    }

    /// The centre of mass at q (world, m) into `com` (3 values) and its 3 × dof Jacobian,
    /// row-major, into `jacobian`.
    pub fn center_of_mass(
        &self,
        q: &[f64],
        com: &mut [f64],
        jacobian: &mut [f64],
    ) -> Result<(), ClientError> {
        check_com_lengths(self.info(), com, jacobian)?;
        let mut out = vec![0.0; 3 + 3 * self.dof()];
        self.kinematics(&KinematicsQuery::CenterOfMass, q, &mut out)?;
        com.copy_from_slice(&out[..3]);
        jacobian.copy_from_slice(&out[3..]);
        Ok(())
    }

    /// Loans a kinematics request for `count` configurations in shared memory (q only, nq
    /// values each); fill it in place, then send. Its answer has `query.output_stride(dof)`
    /// values per configuration.
    pub fn kinematics_batch(
        &self,
        query: &KinematicsQuery,
        count: usize,
    ) -> Result<BatchRequest<'_>, ClientError> {
        let operation = query.operation();
        let links = query.links().len();
        let max = operation.max_count_for(self.dof(), links, self.connection_max_batch());
        if count == 0 || count > max {
            return Err(ClientError::BatchSize { got: count, max });
        }
        let stride = self.nq();
        check_room((count * stride + links) * std::mem::size_of::<f64>())?;
        let request = self.loan_kinematics(query, count)?;
        Ok(BatchRequest::new(
            self,
            request,
            stride,
            query.output_stride(self.dof()),
            count,
        ))
    }

    /// Loans a request of `count` configurations followed by the query's links (written here,
    /// as are the header's link count and reference frame).
    fn loan_kinematics(
        &self,
        query: &KinematicsQuery,
        count: usize,
    ) -> Result<RequestUninit, ClientError> {
        let links = query.links();
        let configs_len = count * self.nq();
        let len = configs_len + links.len();
        let mut request = self.loan(query.operation(), count, len)?;
        if request.payload_mut().len() != len {
            return Err(ClientError::Transport(format!(
                "loaned {} values for a request of {len}",
                request.payload_mut().len()
            )));
        }
        let header = request.user_header_mut();
        header.links = links.len() as u32;
        if let KinematicsQuery::Jacobian { reference, .. } = query {
            header.reference = reference.code();
        }
        let tail = &mut request.payload_mut()[configs_len..];
        for (slot, &link) in tail.iter_mut().zip(links) {
            slot.write(link as f64);
        }
        Ok(request)
    }
}
