// gear_odeint.cpp: the gear-pair model of MODEL.md (relative form, sine STE,
// first harmonics only) integrated with Boost.Odeint's Dormand–Prince 5(4)
// (or, with --stepper, Fehlberg 7(8) or Bulirsch–Stoer), one case per OpenMP
// iteration. A peer for scripts/bench_peers.py and scripts/work_precision.py,
// which build it with
//     g++ -O3 -march=native -fopenmp -std=c++17 gear_odeint.cpp -o gear_odeint
// against Debian's libboost-dev (header-only Odeint).
//
// It computes what `gearscan grid --lyapunov off` computes for x_mean/x_rms:
// from (x0, v0) at t = 0 it integrates n_T forcing periods T = 2π/ω (the
// transient), resets two quadrature states Q1 = ∫(x − c), Q2 = ∫(x − c)²
// with c = x at the start of the record (as gearscan does, which keeps the
// variance free of cancellation), integrates n_S more periods and reports
// x_mean = c + Q1/(n_S T), x_rms = sqrt(Q2/(n_S T) + c (2 Q1/(n_S T) + c)),
// and the state (x, x') at the end of the record, t = (n_T + n_S) T: the
// time of gearscan's last strobe sample (k = n_S − 1 of its `strobe` table;
// gearscan's periods start at phase 0, t = 0 of the case).
//
// Choices made to give Odeint its fastest reasonable form:
//  * state is a fixed-size std::array<double, 4> (x, x', Q1, Q2): no heap,
//    the array algebra unrolls;
//  * the stepper is make_controlled(atol, rtol, runge_kutta_dopri5<state>())
//    (the FSAL controlled stepper: 6 right-hand sides per step), driven by a
//    manual try_step loop so the step size carries over from the transient
//    into the record and steps/rejections can be counted; the last step of
//    each stage is stretched/shortened to land exactly on the stage end
//    (as gearscan does: a step within 1 % of the end lands on it);
//  * no dense output and no observer: nothing but the two quadratures is
//    recorded, so nothing is interpolated or stored;
//  * the right-hand side is one sincos of ωt plus a dozen flops, with the
//    harmonic amplitudes pre-split into A cos φ and A sin φ (as gearscan);
//  * OpenMP `schedule(dynamic, 1)` over cases (cases differ in cost by up
//    to ~5× across ω);
//  * initial step 1e-3 (gearscan's), no maximum step (Odeint's default).
//
// Stepper (--stepper), all driven by the same loop:
//  * `dopri5` (default): make_controlled(atol, rtol, runge_kutta_dopri5), as
//    above;
//  * `fehlberg78`: make_controlled(atol, rtol, runge_kutta_fehlberg78), the
//    non-FSAL controlled Runge–Kutta–Fehlberg 7(8) (13 right-hand sides per
//    step);
//  * `bulirsch_stoer`: bulirsch_stoer(atol, rtol), Odeint's extrapolation
//    stepper with order and step control (its own error checker, Odeint's
//    norm only).
//
// Error control (--norm):
//  * `odeint` (default): Odeint's default_error_checker, i.e. the max norm over
//    all four components of |err| / (atol + rtol (|x_old| + dt |x'_old|)),
//    quadratures included, and Odeint's default step adjuster. This is what
//    a researcher gets from make_controlled.
//  * `rms2`: gearscan's norm: the RMS over (x, x') only of
//    |err| / (atol + rtol |x_old|) (quadratures not error-controlled), still
//    with Odeint's step adjuster. Closer in work per case to gearscan.
//
// Input (stdin): one case per line,
//     omega xi eta f_p lambda_pa1 phi_p1 lambda_ga1 phi_g1 k_a1 phi_k1 e_0 e_r1 phi_r1 x0 v0 n_T n_S
// Output (stdout): one line per case, in input order,
//     index x_mean x_rms steps rejected x_end v_end
// (nan for a case that failed: step size underflow, or |x| + |x'| beyond
// gearscan's divergence limit),
// and on stderr `integration_s <wall seconds of the OpenMP loop>`.
// Usage: gear_odeint [--rtol R] [--atol A] [--threads N] [--norm odeint|rms2]
//                    [--stepper dopri5|fehlberg78|bulirsch_stoer]

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include <omp.h>

#include <boost/numeric/odeint.hpp>

namespace odeint = boost::numeric::odeint;
using state = std::array<double, 4>;

struct Case {
    double omega, xi, eta, f_p, lpa, php, lga, phg, ka, phk, e0, er, phr, x0, v0;
    int n_t, n_s;
};

struct Result {
    double x_mean, x_rms;
    long steps, rejected;
    double x_end, v_end;
};

// The right-hand side, relative form: x'' + D x' + K f(x) = F − e''.
struct Gear {
    double w, two_xi, eta, inv_1p_eta, f_p;
    double pc, ps, gc, gs, kc, ks, ec, es;
    double shift = 0.0;  // c of the quadratures
    explicit Gear(const Case& c)
        : w(c.omega), two_xi(2 * c.xi), eta(c.eta), inv_1p_eta(1 / (1 + c.eta)), f_p(c.f_p),
          pc(c.lpa * std::cos(c.php)), ps(c.lpa * std::sin(c.php)),
          gc(c.lga * std::cos(c.phg)), gs(c.lga * std::sin(c.phg)),
          kc(c.ka * std::cos(c.phk)), ks(c.ka * std::sin(c.phk)),
          ec(c.er * std::cos(c.phr)), es(c.er * std::sin(c.phr)) {}
    void operator()(const state& y, state& dy, double t) const {
        double s, co;
        sincos(w * t, &s, &co);
        const double lp = 1 + pc * co - ps * s;
        const double lg = 1 + gc * co - gs * s;
        const double k = 1 + kc * co - ks * s;
        const double edd = -w * w * (ec * co - es * s);  // e_0 drops out of e''
        const double lam = lp * lp + eta * lg * lg;
        const double d = two_xi * lam;
        const double kk = lam * k * inv_1p_eta;
        const double f = f_p * (lp + eta * lg);
        const double x = y[0];
        const double fx = x > 1.0 ? x - 1.0 : (x < -1.0 ? x + 1.0 : 0.0);  // dead zone
        dy[0] = y[1];
        dy[1] = f - edd - d * y[1] - kk * fx;
        const double u = x - shift;
        dy[2] = u;
        dy[3] = u * u;
    }
};

// gearscan's error norm: RMS over (x, x') only.
template <class Value, class Algebra, class Operations>
struct Rms2Checker {
    typedef Value value_type;
    typedef Algebra algebra_type;
    double atol, rtol;
    Rms2Checker(double a = 1e-6, double r = 1e-6) : atol(a), rtol(r) {}
    template <class State, class Deriv, class Err, class Time>
    value_type error(algebra_type&, const State& x_old, const Deriv&, Err& x_err, Time) const {
        const double a = x_err[0] / (atol + rtol * std::fabs(x_old[0]));
        const double b = x_err[1] / (atol + rtol * std::fabs(x_old[1]));
        return std::sqrt(0.5 * (a * a + b * b));
    }
};

// Controlled Runge–Kutta steppers with FSAL and Bulirsch–Stoer keep state
// that a changed right-hand side invalidates; the others have none.
template <class Stepper>
static auto reset_stepper(Stepper& st, int) -> decltype(st.reset(), void()) { st.reset(); }
template <class Stepper>
static void reset_stepper(Stepper&, long) {}

// Advance from t to t_end exactly, counting steps; dt carries over. False if
// the case failed: the step size underflowed, or (x, x') left `limit` or is
// not finite (diverged, as gearscan's divergence limit).
template <class Stepper>
static bool advance(Stepper& st, Gear& g, state& y, double& t, double t_end, double& dt,
                    long& steps, long& rejected, double limit) {
    while (t < t_end) {
        const double rem = t_end - t;
        const bool land = dt * 1.01 >= rem;
        double h = land ? rem : dt;
        double tt = t;
        if (st.try_step(std::ref(g), y, tt, h) == odeint::success) {
            ++steps;
            t = land ? t_end : tt;
            // A step shortened to land says nothing against the step before it.
            dt = land ? std::fmax(h, dt) : h;
            if (!(std::fabs(y[0]) + std::fabs(y[1]) <= limit)) return false;
        } else {
            ++rejected;
            dt = h;
            if (!(dt > 1e-14 * t_end)) return false;
        }
    }
    return true;
}

template <class Stepper>
static Result run_case(const Case& c, Stepper st) {
    Gear g(c);
    const double T = 2 * M_PI / c.omega;
    state y{c.x0, c.v0, 0.0, 0.0};
    double t = 0.0, dt = 1e-3;
    Result r{NAN, NAN, 0, 0, NAN, NAN};
    // gearscan's divergence limit: 1e3 × (1 + |rest state| + |initial state|).
    const double limit = 1e3 * (1 + 2 * (std::fabs(c.x0) + std::fabs(c.v0)));
    if (!advance(st, g, y, t, c.n_t * T, dt, r.steps, r.rejected, limit)) return r;
    // Start the record: quadratures from zero about c = x(t_T).
    g.shift = y[0];
    y[2] = y[3] = 0.0;
    reset_stepper(st, 0);  // the FSAL derivative changed with c
    if (!advance(st, g, y, t, (c.n_t + c.n_s) * T, dt, r.steps, r.rejected, limit)) return r;
    const double tw = c.n_s * T;
    const double m = y[2] / tw, q2 = y[3] / tw, cs = g.shift;
    r.x_mean = cs + m;
    r.x_rms = std::sqrt(std::fmax(0.0, q2 + cs * (2 * m + cs)));
    r.x_end = y[0];
    r.v_end = y[1];
    return r;
}

int main(int argc, char** argv) {
    double rtol = 1e-8, atol = 1e-8;
    int threads = 0;
    std::string norm = "odeint", stepper = "dopri5";
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> const char* {
            if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", a.c_str()); std::exit(2); }
            return argv[++i];
        };
        if (a == "--rtol") rtol = std::atof(next());
        else if (a == "--atol") atol = std::atof(next());
        else if (a == "--threads") threads = std::atoi(next());
        else if (a == "--norm") norm = next();
        else if (a == "--stepper") stepper = next();
        else { std::fprintf(stderr, "unknown argument %s\n", a.c_str()); return 2; }
    }
    if (norm != "odeint" && norm != "rms2") { std::fprintf(stderr, "--norm odeint|rms2\n"); return 2; }
    if (stepper != "dopri5" && stepper != "fehlberg78" && stepper != "bulirsch_stoer") {
        std::fprintf(stderr, "--stepper dopri5|fehlberg78|bulirsch_stoer\n");
        return 2;
    }
    if (stepper == "bulirsch_stoer" && norm != "odeint") {
        std::fprintf(stderr, "--stepper bulirsch_stoer has Odeint's norm only\n");
        return 2;
    }
    if (threads > 0) omp_set_num_threads(threads);

    std::vector<Case> cases;
    Case c;
    while (std::cin >> c.omega >> c.xi >> c.eta >> c.f_p >> c.lpa >> c.php >> c.lga >> c.phg >>
           c.ka >> c.phk >> c.e0 >> c.er >> c.phr >> c.x0 >> c.v0 >> c.n_t >> c.n_s)
        cases.push_back(c);
    const long n = (long)cases.size();
    std::vector<Result> res(n);

    typedef odeint::runge_kutta_dopri5<state> dopri5;
    typedef odeint::controlled_runge_kutta<
        dopri5, Rms2Checker<double, dopri5::algebra_type, dopri5::operations_type>>
        rms2_stepper;
    typedef odeint::runge_kutta_fehlberg78<state> fehlberg78;
    typedef Rms2Checker<double, fehlberg78::algebra_type, fehlberg78::operations_type> rms2_78;
    typedef odeint::controlled_runge_kutta<fehlberg78, rms2_78> rms2_stepper78;
    const bool rms2 = norm == "rms2";

    const double t0 = omp_get_wtime();
#pragma omp parallel for schedule(dynamic, 1)
    for (long i = 0; i < n; ++i) {
        if (stepper == "bulirsch_stoer")
            res[i] = run_case(cases[i], odeint::bulirsch_stoer<state>(atol, rtol));
        else if (stepper == "fehlberg78" && rms2)
            res[i] = run_case(cases[i], rms2_stepper78(rms2_78(atol, rtol)));
        else if (stepper == "fehlberg78")
            res[i] = run_case(cases[i], odeint::make_controlled(atol, rtol, fehlberg78()));
        else if (rms2)
            res[i] = run_case(cases[i], rms2_stepper(
                Rms2Checker<double, dopri5::algebra_type, dopri5::operations_type>(atol, rtol)));
        else
            res[i] = run_case(cases[i], odeint::make_controlled(atol, rtol, dopri5()));
    }
    const double secs = omp_get_wtime() - t0;

    for (long i = 0; i < n; ++i)
        std::printf("%ld %.17g %.17g %ld %ld %.17g %.17g\n", i, res[i].x_mean, res[i].x_rms,
                    res[i].steps, res[i].rejected, res[i].x_end, res[i].v_end);
    long failed = 0;
    for (const Result& r : res) failed += std::isnan(r.x_rms);
    std::fprintf(stderr, "integration_s %.6f threads %d cases %ld failed %ld\n", secs, omp_get_max_threads(), n,
                 failed);
    return 0;
}
