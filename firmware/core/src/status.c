#include "hdc/status.h"

const char *hdc_status_name(hdc_status status)
{
    switch (status) {
    case HDC_OK: return "ok";
    case HDC_E_NULL: return "null pointer";
    case HDC_E_NOT_FINITE: return "value is NaN or infinite";
    case HDC_E_TS: return "task period Ts must be in (0, 1] s";
    case HDC_E_JOINT_RATIO: return "joint/task rate ratio must be in [1, 1000]";
    case HDC_E_TASK_DELAY: return "task delay must be in [0, joint_ratio] joint ticks";
    case HDC_E_ARM: return "arm kind unknown or link length/mass out of range";
    case HDC_E_SURFACE: return "surface invalid (kind, radius <= 0, zero normal, tip at centre)";
    case HDC_E_SELECTION: return "force-axis selection has bits beyond the task dimension";
    case HDC_E_K_STAR: return "equivalent stiffness k* must be > 0";
    case HDC_E_FORCE_GAINS: return "force-loop gains invalid";
    case HDC_E_VELOCITY_GAINS: return "velocity-loop gains invalid";
    case HDC_E_RHO: return "sliding amplitude rho must be >= 0";
    case HDC_E_BOUNDARY_LAYER: return "boundary layer width must be >= 0";
    case HDC_E_B0: return "nominal inertia B0 must be > 0";
    case HDC_E_TORQUE_LIMIT: return "torque saturation must be > 0";
    case HDC_E_NOMINAL_MODEL: return "unknown nominal model";
    case HDC_E_SINGULARITY: return "singularity threshold and damping must be > 0";
    case HDC_E_LAW: return "unknown task law";
    case HDC_E_INTEGRAL_LIMIT: return "integral limit must be >= 0";
    case HDC_E_RETUNE: return "only gains may change while the controller runs (rates, task, model and geometry are locked)";
    case HDC_E_SUPERVISION: return "a supervision limit (meas_hold_max, force_max_age, setpoint_max_age, sync_timeout_cycles) is outside its table range";
    default: return "unknown status";
    }
}
