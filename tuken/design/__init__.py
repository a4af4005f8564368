"""tuken.design: controller design of Chapter 5 of Tuken (1991).

RST pole-zero placement with the modified observer search (Sections 5.2-5.3), design
reports, Smith predictor (5.4), feedforward compensator (5.5, Fortran ``feedcom``),
the runtime controller with actuator limits and anti-windup (5.6), the safe controller
and safe feedforward of the adaptive regulator (Eqs 5.23-5.25, 5.31), and the
recomputation of the printed designs of Chapter 6.

All polynomials are coefficient arrays in descending powers of z; plants may also be given as
python-control ``TransferFunction`` objects (discrete, or continuous with ``h``), and designs
return their controller, closed-loop and sensitivity functions as ``TransferFunction``s.
"""
from tuken.design._discrete import tustin, zoh
from tuken.design.controller import LoopSimulation, RSTController, simulate_loop
from tuken.design.dissertation import SETUPS, reproduce_equations, reproduction_designs, rounding_sensitivity
from tuken.design.feedforward import FeedforwardDesign, feedforward, zero_test
from tuken.design.placement import (
                                    DesiredModel,
                                    PolePlacementDesign,
                                    SearchStep,
                                    desired_model,
                                    plant_polynomials,
                                    pole_placement,
                                    second_order_poles,
)
from tuken.design.report import (
    DesignReport,
    LoopReport,
    MismatchScan,
    StepResponse,
    close_loop,
    closed_loop_step,
    first_destabilising_delay,
    mismatch_scan,
)
from tuken.design.safe import (
                                    engine_design,
                                    parameters_reasonable,
                                    safe_controller,
                                    safe_feedforward,
                                    safe_plant,
)
from tuken.design.smith import SmithPredictor

__all__ = [
    "DesiredModel", "SearchStep", "PolePlacementDesign", "desired_model", "pole_placement",
    "second_order_poles", "plant_polynomials", "DesignReport", "StepResponse", "closed_loop_step",
    "LoopReport", "MismatchScan", "close_loop", "mismatch_scan", "first_destabilising_delay",
    "FeedforwardDesign", "feedforward", "zero_test", "SmithPredictor", "RSTController",
    "LoopSimulation", "simulate_loop", "safe_controller", "safe_feedforward", "safe_plant",
    "parameters_reasonable", "engine_design", "reproduce_equations",
    "reproduction_designs", "rounding_sensitivity", "SETUPS", "zoh", "tustin",
]
