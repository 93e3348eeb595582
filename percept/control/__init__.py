"""Controllers: the interface and registry (:mod:`percept.control.base`) and the shipped
controllers. Importing this package registers them (oracle, direct, insert_one*, dlr_pf)."""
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
from percept.control import direct, dlr, insert_one, oracle  # noqa: F401  (registration)

__all__ = ["Action", "Controller", "ScriptConfig", "TaskKnowledge", "controller_class", "controller_names",
           "make_controller", "register_controller"]
