use mrsfd_core::{Film, FilmQuadrature, Model};
fn main() {
    let m = Model::article();
    let (i, r, v) = (0.12395564238802738, [0.0, 0.0], [0.31622776601683794, 0.0]);
    for n in [40, 80, 160, 320] {
        let film = Film::new(
            &m,
            FilmQuadrature {
                arc_points: n,
                edge_points: 4,
            },
        )
        .unwrap()
        .unwrap();
        let j = film.force(i, r, v).unwrap().jacobian;
        let h = 1e-6 * 0.316;
        let fp = film.force(i, r, [v[0], h]).unwrap().force;
        let fm = film.force(i, r, [v[0], -h]).unwrap().force;
        let f = film.force(i, r, v).unwrap().force;
        println!(
            "n {n}: J11 {} FD {} secant {}",
            j[1][1],
            (fp[1] - fm[1]) / (2.0 * h),
            f[0] / v[0]
        );
    }
}
