//! The catalog: what the server tells clients about each model it serves.

use torqued_dynamics::model::Model;
use torqued_shared::catalog::{CatalogJoint, CatalogModel};
use torqued_shared::services::model_service_name;

pub(crate) fn catalog_entry(model: &Model) -> CatalogModel {
    CatalogModel {
        name: model.name().to_string(),
        service: model_service_name(model.name()),
        dof: model.dof(),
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
    }
}
