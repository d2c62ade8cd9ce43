use flexlink::integrate::Method;
use flexlink::model::Model;
use flexlink::scene::Scene;
use flexlink::simulate::{Grid, JointDrive, Simulation, forces::ForceInput};
use flexlink::trajectory::Drive;
fn main() {
    let s = Scene::from_file(std::path::Path::new(&std::env::args().nth(1).unwrap())).unwrap();
    let m = Model::from_scene(&s).unwrap();
    let drive = match &s.drive {
        Some(Drive::Forces { f1, f2 }) => {
            JointDrive::Forces(ForceInput::Expr([f1.clone(), f2.clone()]))
        }
        Some(Drive::Motion { q1, q2 }) => JointDrive::Motion([q1.clone(), q2.clone()]),
        None => JointDrive::Forces(ForceInput::Zero),
    };
    let sv = s.solver.as_ref().unwrap();
    let grid = Grid {
        duration: sv.duration,
        steps: sv.steps,
        substeps: sv.substeps,
    };
    let mut st = Method::from_solver(sv).stepper();
    let t0 = std::time::Instant::now();
    let o = Simulation::new(&m, &drive).run(st.as_mut(), grid, [0.0; 2], [0.0; 2], &mut |_| {});
    println!(
        "{:?} {:?} work {} diss {} hub {} E {} fail {:?}",
        t0.elapsed(),
        o.counters,
        o.work,
        o.dissipation,
        o.hub_work,
        o.rows.last().unwrap().energy,
        o.failure
    );
}
