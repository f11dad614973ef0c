use roost_ode::equilibria::*;
use roost_ode::*;
fn main() {
    for kind in [ModelKind::Paper, ModelKind::TwoPopulation] {
    for (mu, gamma) in [(0.001, 1667.0), (0.001, 250.0), (0.001, 180.0), (1.5, 1667.0), (1.5, 50.0), (1.5, 20.0)] {
        let m = Model::new(kind, Params { mu, gamma, ..Params::default() }).unwrap();
        let t = std::time::Instant::now();
        let xs = roots(&m, Target::Critical { lo: 0.0, hi: 1.0 });
        let el = t.elapsed();
        let f: Vec<_> = xs.iter().map(|&x| (m.reduce(x).rho, x)).collect();
        let e0 = equilibria(&m, 0.0);
        let e1 = equilibria(&m, 1.0);
        println!("{kind:?} mu={mu} g={gamma}: folds {f:?} ({el:?})");
        println!("   rho=0: {:?}", e0.iter().map(|e| (e.phi_b, e.phi_w, e.stability)).collect::<Vec<_>>());
        println!("   rho=1: {:?}", e1.iter().map(|e| (e.phi_b, e.phi_w, e.stability)).collect::<Vec<_>>());
    }}
}
