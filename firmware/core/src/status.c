#include "hdc/status.h"

const char *hdc_status_name(hdc_status status)
{
    switch (status) {
    case HDC_OK: return "ok";
    case HDC_E_NULL: return "null pointer";
    case HDC_E_NOT_FINITE: return "value is NaN or infinite";
    case HDC_E_TS: return "task period Ts must be in (0, 1] s";
    case HDC_E_JOINT_RATIO: return "joint_ratio must be in [1, 1000]; on the drive in [1, 100] (its parameter table) and a divisor of 60000 (the SYNC cycle wrap)";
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
    case HDC_E_TORQUE_LIMIT: return "torque saturation tau_max must be > 0 N m";
    case HDC_E_NOMINAL_MODEL: return "unknown nominal model";
    case HDC_E_SINGULARITY: return "singularity threshold and damping must be > 0";
    case HDC_E_LAW: return "unknown task law";
    case HDC_E_INTEGRAL_LIMIT: return "integral limit must be >= 0";
    case HDC_E_RETUNE: return "only gains may change while the controller runs (rates, task, model and geometry are locked)";
    case HDC_E_SUPERVISION: return "a supervision limit (meas_hold_max, force_max_age, setpoint_max_age, sync_timeout_cycles) is outside its table range";
    /* the drive's limits; tests/core/test_refusals.py checks the numbers against the table */
    case HDC_E_TORQUE_WIRE: return "torque saturation tau_max must be <= 655 N m (the TORQUE_CMD range)";
    case HDC_E_MEAS_HOLD_MAX: return "meas_hold_max must be in [0, 10] joint cycles";
    case HDC_E_FORCE_MAX_AGE: return "force_max_age must be in [1, 1000] joint cycles";
    case HDC_E_SETPOINT_MAX_AGE: return "setpoint_max_age must be in [1, 1000] joint cycles";
    case HDC_E_SYNC_TIMEOUT: return "sync_timeout_cycles must be in [1, 1000] joint periods";
    case HDC_E_START_TIMEOUT: return "start_timeout must be in [1, 60000] joint cycles";
    case HDC_E_DRIVE_JOINTS: return "the drive carries exactly 2 joints (JOINT1/2_MEAS, TORQUE_CMD)";
    default: return "unknown status";
    }
}
