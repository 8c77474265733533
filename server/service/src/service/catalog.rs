//! The catalog: what the server tells clients about each model it serves.

use torqued_dynamics::model::Model;
use torqued_shared::catalog::{CatalogJoint, CatalogModel, CatalogPayload};
use torqued_shared::services::ATTACH_SERVICE_NAME;

/// The vector lengths of `model` as the protocol states them.
pub(crate) fn shape(model: &Model) -> torqued_shared::Shape {
    torqued_shared::Shape {
        nq: model.nq(),
        nv: model.dof(),
        free_flyer: model.base().is_some(),
    }
}

/// The catalog entry of `model` at version `version`.
pub(crate) fn catalog_entry(model: &Model, version: u32) -> CatalogModel {
    CatalogModel {
        name: model.name().to_string(),
        service: ATTACH_SERVICE_NAME.to_string(),
        dof: model.dof(),
        nq: model.nq(),
        root_joint: model.root_joint().name().to_string(),
        gravity: model.gravity().to_array(),
        total_mass: model.total_mass(),
        joints: model
            .joints()
            .iter()
            .map(|j| CatalogJoint {
                name: j.name.clone(),
                kind: j.kind.name().to_string(),
                lower: j.limits.map(|l| l.lower),
                upper: j.limits.map(|l| l.upper),
            })
            .collect(),
        links: model.link_names().to_vec(),
        version,
        payloads: model
            .payloads()
            .iter()
            .map(|(link, p)| CatalogPayload {
                link: link.clone(),
                mass: p.mass,
                com: p.com.to_array(),
                inertia: [
                    p.inertia_about_com.x_axis.x,
                    p.inertia_about_com.y_axis.x,
                    p.inertia_about_com.z_axis.x,
                    p.inertia_about_com.y_axis.y,
                    p.inertia_about_com.z_axis.y,
                    p.inertia_about_com.z_axis.z,
                ],
            })
            .collect(),
        friction_available: model.gives_friction(),
    }
}
