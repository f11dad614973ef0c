use roost_ode::equilibria::*;
use roost_ode::integrate::*;
use roost_ode::*;
fn main() {
    let m = Model::new(ModelKind::Paper, Params::default()).unwrap();
    let e = &equilibria(&m, 0.5)[0];
    println!("{:?}", e);
    for u0 in [[0.01, 0.89, 0.0], [0.0100354, 0.8931668, 0.0], [0.0101, 0.8932, 0.0]] {
        let tr = integrate(&m, &u0, 0.5, 5e5, &Tolerances::default()).unwrap();
        let k = tr.t.len();
        for i in [1, 2, 5, 10, k / 4, k / 2, k - 1] { println!("{} {:?}", tr.t[i], tr.u[i]); }
    }
}
