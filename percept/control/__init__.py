"""Controllers: the interface and registry (:mod:`percept.control.base`) and the shipped
controllers. Importing this package registers them (oracle, direct, insert_one*, ea_ctfvs, ea_ctfvs_whole, end_to_end, icp, icp_kpts)."""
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
from percept.control import direct, ea_ctfvs, ea_ctfvs_icp, insert_one, oracle  # noqa: F401  (registration)

__all__ = ["Action", "Controller", "ScriptConfig", "TaskKnowledge", "controller_class", "controller_names",
           "make_controller", "register_controller"]
