"""Controllers: the interface and registry (:mod:`percept.control.base`) and the shipped
controllers. Importing this package registers them (oracle, direct, insert_one*, ea_ctfvs, ea_ctfvs_whole,
end_to_end, icp, icp_kpts, hybrid_vs, hybrid_vs_threshold, pbvs, dlr_pf)."""
from percept.control.base import (
    Action,
    Controller,
    ScriptConfig,
    TaskKnowledge,
    controller_class,
    controller_names,
    make_controller,
    register_controller,
)
from percept.control import direct, dlr, ea_ctfvs, ea_ctfvs_fixed, ea_ctfvs_icp, hybrid_vs, insert_one, oracle, pbvs  # noqa: F401  (registration)

__all__ = ["Action", "Controller", "ScriptConfig", "TaskKnowledge", "controller_class", "controller_names",
           "make_controller", "register_controller"]
