//! Hand-derived cases: a one-link pendulum and Craig's planar two-link arm (point masses at the
//! link ends, gravity along −y), both in closed form.

use torqued_dynamics::model::dh::DhTable;
use torqued_dynamics::model::urdf::{parse_urdf, UrdfOptions};
use torqued_dynamics::{gravity, rnea, Data, Model};

const G: f64 = 9.81;

fn close(got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
        "got {got}, want {want}"
    );
}

#[test]
fn one_link_pendulum() {
    // A body of mass m hanging at distance l below a joint about y, inertia Ic about its COM.
    let (m, l, ic) = (2.5, 0.4, 0.03);
    let urdf = format!(
        r#"<robot name="pendulum">
          <link name="base"/>
          <link name="bob"><inertial><origin xyz="0 0 {}"/><mass value="{m}"/>
            <inertia ixx="0.01" ixy="0" ixz="0" iyy="{ic}" iyz="0" izz="0.02"/></inertial></link>
          <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/>
            <origin xyz="0.1 0.2 1.0"/><axis xyz="0 1 0"/></joint>
        </robot>"#,
        -l
    );
    let model = Model::build(&parse_urdf(&urdf, UrdfOptions::default()).unwrap()).unwrap();
    let mut data = Data::new(&model);
    let mut tau = [0.0];
    for &(q, qd, qdd) in &[
        (0.0, 0.0, 0.0),
        (0.7, 1.3, -2.0),
        (-2.1, -0.4, 3.3),
        (3.0, 5.0, 0.5),
    ] {
        rnea(&model, &mut data, &[q], &[qd], &[qdd], &mut tau).unwrap();
        // Velocity does not enter: the COM moves on a circle about a fixed axis.
        close(tau[0], (ic + m * l * l) * qdd + m * G * l * f64::sin(q));
        gravity(&model, &mut data, &[q], &mut tau).unwrap();
        close(tau[0], m * G * l * f64::sin(q));
    }
}

#[test]
fn craig_planar_two_link_arm() {
    let (m1, m2, l1, l2) = (1.7, 0.9, 0.6, 0.45);
    let table = format!(
        r#"
        convention = "modified"
        gravity = [0.0, {}, 0.0]
        [[joints]]
        a = 0.0
        alpha = 0.0
        d = 0.0
        mass = {m1}
        com = [{l1}, 0.0, 0.0]
        inertia = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        [[joints]]
        a = {l1}
        alpha = 0.0
        d = 0.0
        mass = {m2}
        com = [{l2}, 0.0, 0.0]
        inertia = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        "#,
        -G
    );
    let description = DhTable::parse_toml(&table)
        .unwrap()
        .to_description("twolink")
        .unwrap();
    let model = Model::build(&description).unwrap();
    let mut data = Data::new(&model);
    let mut tau = [0.0; 2];
    let cases: [([f64; 2], [f64; 2], [f64; 2]); 3] = [
        ([0.3, -0.8], [1.1, -0.6], [0.4, 2.0]),
        ([2.0, 1.0], [-3.0, 0.5], [-1.0, -0.25]),
        ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
    ];
    for (q, qd, qdd) in cases {
        let (c1, s2, c2) = (q[0].cos(), q[1].sin(), q[1].cos());
        let c12 = (q[0] + q[1]).cos();
        let want1 = m2 * l2 * l2 * (qdd[0] + qdd[1])
            + m2 * l1 * l2 * c2 * (2.0 * qdd[0] + qdd[1])
            + (m1 + m2) * l1 * l1 * qdd[0]
            - m2 * l1 * l2 * s2 * qd[1] * qd[1]
            - 2.0 * m2 * l1 * l2 * s2 * qd[0] * qd[1]
            + m2 * l2 * G * c12
            + (m1 + m2) * l1 * G * c1;
        let want2 = m2 * l1 * l2 * c2 * qdd[0]
            + m2 * l1 * l2 * s2 * qd[0] * qd[0]
            + m2 * l2 * G * c12
            + m2 * l2 * l2 * (qdd[0] + qdd[1]);
        rnea(&model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
        close(tau[0], want1);
        close(tau[1], want2);
        gravity(&model, &mut data, &q, &mut tau).unwrap();
        close(tau[0], m2 * l2 * G * c12 + (m1 + m2) * l1 * G * c1);
        close(tau[1], m2 * l2 * G * c12);
    }
}

#[test]
fn polar_arm_with_a_prismatic_joint() {
    // A point mass m on a radial slider (prismatic along x) turning about the vertical z axis:
    // τ1 = m r² θ̈ + 2 m r ṙ θ̇,  f2 = m (r̈ − r θ̇²); gravity along −z does no work on either.
    let m = 1.3;
    let urdf = format!(
        r#"<robot name="polar">
          <link name="base"/>
          <link name="turret"/>
          <link name="slider"><inertial><mass value="{m}"/>
            <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
          <joint name="turn" type="continuous"><parent link="base"/><child link="turret"/>
            <axis xyz="0 0 1"/></joint>
          <joint name="reach" type="prismatic"><parent link="turret"/><child link="slider"/>
            <axis xyz="1 0 0"/><limit lower="0" upper="2" effort="1" velocity="1"/></joint>
        </robot>"#
    );
    let model = Model::build(&parse_urdf(&urdf, UrdfOptions::default()).unwrap()).unwrap();
    let mut data = Data::new(&model);
    let mut tau = [0.0; 2];
    for (q, qd, qdd) in [
        ([0.4, 0.7], [1.5, -0.3], [0.2, 0.9]),
        ([-2.0, 1.2], [-0.5, 0.8], [-1.0, 0.0]),
    ] {
        let (r, rd, rdd) = (q[1], qd[1], qdd[1]);
        rnea(&model, &mut data, &q, &qd, &qdd, &mut tau).unwrap();
        close(tau[0], m * r * r * qdd[0] + 2.0 * m * r * rd * qd[0]);
        close(tau[1], m * (rdd - r * qd[0] * qd[0]));
    }
    // Along a vertical slider the force carries the weight.
    let vertical = urdf.replace(r#"<axis xyz="1 0 0"/>"#, r#"<axis xyz="0 0 1"/>"#);
    let model = Model::build(&parse_urdf(&vertical, UrdfOptions::default()).unwrap()).unwrap();
    let mut data = Data::new(&model);
    rnea(
        &model,
        &mut data,
        &[0.3, 0.5],
        &[2.0, 0.1],
        &[0.0, 1.5],
        &mut tau,
    )
    .unwrap();
    close(tau[1], m * (1.5 + G));
    gravity(&model, &mut data, &[0.3, 0.5], &mut tau).unwrap();
    close(tau[1], m * G);
}
