use railfdi_vehicle::*;
fn main() {
    let model = VehicleModel::new(VehicleParams::default()).unwrap();
    for zero in [false, true] {
    let mut d = model.healthy_damping();
    if zero { d[0] = 0.0; }
    let a = model.modes_of(&model.state_space(&d)).unwrap();
    for m in &a.modes { println!("{:?} {:.5} {:.4} {:?}", m.label.map(|l| l.name()), m.frequency_hz, m.damping_ratio, m.participation.iter().map(|r| r.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>()).collect::<Vec<_>>()); }
    println!("{:?}", a.real_poles);
    }
}
