//! Explicit Runge-Kutta integrators: fixed-step RK4 and adaptive Dormand-Prince RK45.
