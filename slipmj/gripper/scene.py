"""A scene description: what slipmj needs to know about a gripper's MJCF, and nothing more.

A scene is a plain MJCF file plus a small YAML description beside it (``scene.yaml`` beside
``scene.xml``; docs/scenes.md lists the fields). The description *names* things: the held
object (a body, on a slide joint or a free joint), the slip direction, the pads (geoms) and
how their contacts with the object are found (explicit ``<pair>``s or any contact between a
pad geom and the object's geoms), the grip actuator(s) with the share of the controller's
total normal force each one gets, the keyframe and the cameras. Everything else is
*computed* from the compiled model (:class:`SceneIndex`), never assumed:

* the pads' contact normals and frames (from the contacts at the keyframe), which of a
  pair's two tangential coefficients lies along the slip, and that the slip is tangent;
* the usable slip: how far the object can slip along the slip direction before its
  trailing end passes the pads' leading end, from each geom's exact extent along that
  direction (box, sphere, capsule, cylinder, ellipsoid: closed forms; mesh: its vertices;
  other types: their bounding box);
* the slip velocity as a linear function of ``qvel`` (a slide joint: its velocity times the
  sign of its axis on the slip direction; a free joint: its linear velocity on the slip
  direction minus the pads' velocity on it, from their Jacobians at the keyframe);
* which joints move the pads (the nonzero columns of the pads' Jacobians).

:class:`Scene` loads and checks a description; every refusal is one line naming the
description file and the entry (``scene.yaml: pads[1].geom: the model has no geom named
'pad_x'``). Shipped scenes sit in ``slipmj/models/<gripper>/*.yaml`` and are addressed by
their ``name`` (:func:`shipped`, :func:`resolve`).

Units: m, kg, N, s.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.resources
import math
import pathlib
import warnings
from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from slipmj.errors import ModelError
from slipmj.gripper import compliance, drive, model_files
from slipmj.gripper import force_map as fm
from slipmj.gripper.compliance import SPRING_PREFIX
from slipmj.safe_input import BoundedLoader, NotRegularFile, Refused, read_file, read_text

#: Where the shipped scenes live (package data).
MODELS = importlib.resources.files("slipmj") / "models"
#: The scene a run gets when none is named.
DEFAULT_SCENE = "bar"
#: Steps at the keyframe before the contacts are read (the contact settles in a few
#: time constants of 2 steps).
CHECK_STEPS = 20
#: ... and for at least this long (s): a soft pad (contact "soft", rung L1) settles in a
#: few of its own time constants, 1 / sqrt(k / m) = 2.2 ms at 1e4 N/m on 50 g fingers.
CHECK_TIME = 0.02  # (s)
#: Most steps of that check: a timestep under CHECK_TIME / this is refused (s).
MAX_CHECK_STEPS = 100_000
#: Contact-sensor name prefix slipmj adds, one sensor per pad.
SENSOR_PREFIX = "slipmj_pad_force_"
#: Per-contact sensor name prefix slipmj adds to a free object's pads, one per pad, with
#: ``CONE_SLOTS`` slots of (found, force in the contact frame, torque in it).
CONE_PREFIX = "slipmj_pad_cone_"
CONE_SLOTS = 4
#: The user sensor slipmj adds (its callback slot runs the friction law, callback.py).
USER_SENSOR = "slipmj_step"
#: The name slipmj gives an unnamed pad (``pads[i]: {body, index}``) in its model.
PAD_NAME_PREFIX = "slipmj_pad_"
#: The name slipmj gives an unnamed geom that could touch the object, and the prefix of
#: the contact sensors (one per such geom, its contacts' count) that watch them.
STRAY_PREFIX = "slipmj_geom_"
STRAY_SENSOR_PREFIX = "slipmj_stray_"
#: The pad forces the load check squeezes with: these fractions of the largest the
#: actuators can apply, at most ``CHECK_FORCE_TOP`` (N): 10, 25 and 50 N on the shipped
#: scenes, from the least the paper's grid commands (K_P = 10 N s/m at 1 m/s).
CHECK_FRACTIONS = (0.2, 0.5, 1.0)
CHECK_FORCE_TOP = 50.0  # (N)
#: ... each until the pads have pressed it for this many steps in a row (-), at most
#: this long (s): a linkage rings after its force changes.
CHECK_STEADY = 10
CHECK_MAX_TIME = 0.5  # (s)
#: The joint types (as ints) whose qpos is one number per dof.
HINGE_SLIDE = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
#: A direction within this of a world axis (or of another direction) counts as it (-).
AXIS_TOL = 1e-6
#: The grip actuators' force must reach the pads as their total normal force within this
#: fraction at the keyframe (-).
FORCE_MAP_TOL = 1e-2


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ObjectEntry(_Strict):
    """The held object: a body and its joint (a slide joint or a free joint)."""

    body: str
    joint: str


class PadEntry(_Strict):
    """A pad: a geom on a finger, by name (``geom``), or, for an unnamed geom of a model
    as published, by its body and its place among that body's geoms (``body``, ``index``
    from 0, in the file's order; slipmj names it ``slipmj_pad_<i>`` in its copy of the
    model, the file is not changed); with ``contacts: pairs``, the ``<pair>``s it touches
    the object through."""

    geom: str | None = None
    body: str | None = None
    index: int | None = Field(default=None, ge=0)
    pairs: tuple[str, ...] = ()

    @model_validator(mode="after")
    def _named_once(self):
        if (self.geom is None) == (self.body is None):
            raise ValueError("expected a geom name, or a body and the geom's index in it")
        if (self.body is None) != (self.index is None):
            raise ValueError("expected both body and index (the geom's place in the body)")
        return self

    def label(self) -> str:
        """How messages name it."""
        if self.geom is not None:
            return repr(self.geom)
        return f"geom {self.index} of body {self.body!r}"


class GripEntry(_Strict):
    """A grip actuator, its share of the effort (-) and how it is driven
    (:mod:`slipmj.gripper.drive`): ``target`` (its ctrl set every step so that its force is
    what the force map asks: a force for a force actuator, a target for a position servo)
    or ``force`` (a position servo replaced at load by a force actuator on the same
    transmission, its forcerange as the new ctrlrange)."""

    actuator: str
    share: float = Field(gt=0.0, le=1.0)
    drive: Literal["target", "force"] = "target"


class PadContactEntry(_Strict):
    """The pads' contact settings slipmj writes into its copy of the model (``contacts:
    geoms``; the pads' priority makes them the contact's): for a gripper as published, whose
    pads carry settings made for other purposes. The file itself is not changed."""

    condim: Literal[3, 4, 6]
    torsion: float = Field(gt=0.0)  # m: the torsional friction coefficient
    solimp: tuple[float, float, float] = (0.99, 0.99, 0.001)


class SolverEntry(_Strict):
    """MuJoCo options of one contact solver (``GripperSettings.contact`` names it); a
    scene's description is the one place they are written (models/gripper/README.md
    derives the bar's). A new solver option is a field here and one line of
    :func:`slipmj.gripper.model.apply_settings`.

    ``impratio_stuck``: if given, the impratio of a simulation while its object is stuck
    (written per simulation), ``impratio`` while it slides. ``noslip_tolerance``: MuJoCo's
    ``option/noslip_tolerance`` (the noslip sweeps stop once a sweep lowers the scaled
    cost by less), or None for the MJCF's; ``noslip_iterations`` is then the cap on the
    sweeps of a step, and ``noslip_iterations_near_stop``, if given, the cap written per
    simulation on the steps that may stop the object (its speed would reach zero within
    a few steps at its deceleration, or it stuck moments ago): there the sweeps run to
    the tolerance (the free-object scenes, docs/ladder-physics.md).
    """

    impratio: float = Field(gt=0.0)
    noslip_iterations: int = Field(ge=0)
    impratio_stuck: float | None = Field(default=None, gt=0.0)
    noslip_tolerance: float | None = Field(default=None, ge=0.0)
    noslip_iterations_near_stop: int | None = Field(default=None, ge=1)


#: The bar scene's description: its solvers are those of a description that gives none.
BAR_DESCRIPTION = MODELS / "gripper" / "scene.yaml"


@functools.lru_cache(maxsize=1)
def bar_solvers() -> dict[str, SolverEntry]:
    """The bar scene's solvers (its description's ``solvers:``; models/gripper/README.md,
    "Contact friction")."""
    return dict(load(pathlib.Path(str(BAR_DESCRIPTION))).description.solvers)


class SceneFile(_Strict):
    """The YAML description, validated (extra keys are errors)."""

    name: str = Field(pattern=r"^[a-z0-9][a-z0-9_-]*$")
    gripper: str
    model: str
    object: ObjectEntry
    slip: Literal["joint"] | tuple[float, float, float] = "joint"
    contacts: Literal["pairs", "geoms"]
    pads: tuple[PadEntry, ...] = Field(min_length=1)
    grip: tuple[GripEntry, ...] = Field(min_length=1)
    keyframe: str
    cameras: tuple[str, ...] = ()
    mark_site: str | None = None
    #: MuJoCo ``tactile`` sensors, one per pad body (their taxels' speeds are what
    #: ``GripperSettings(slip_sensor="tactile")`` reads); none: that choice is refused.
    tactile: tuple[str, ...] = ()
    #: "lifted": the pairs' coefficient across the slip is raised (the bar's noslip guard,
    #: :func:`slipmj.gripper.friction.tangent_coefficients`); "equal": both tangential
    #: coefficients are the slip's (isotropic friction, the only choice for ``geoms``).
    cross_slip_friction: Literal["lifted", "equal"] = "equal"
    #: the contact solvers by name; none given: the bar scene's (:func:`bar_solvers`)
    solvers: dict[str, SolverEntry] = Field(default_factory=lambda: bar_solvers())
    #: ``contacts: geoms`` only: the pads' condim, torsional coefficient and solimp, written
    #: into slipmj's copy of the model (None: the model's own)
    pad_contact: PadContactEntry | None = None

    @field_validator("grip")
    @classmethod
    def _shares_sum_to_one(cls, grip):
        total = sum(g.share for g in grip)
        if abs(total - 1.0) > 1e-9:
            raise ValueError(f"the shares must sum to 1, got {total:g}")
        return grip

    @field_validator("solvers")
    @classmethod
    def _has_noslip(cls, solvers):
        if "noslip" not in solvers:
            raise ValueError("expected a solver named 'noslip' (the default)")
        return solvers


class SceneError(ModelError):
    """A scene description that does not fit its model: ``FILE: ENTRY: reason``, one line."""

    def __init__(self, source, entry: str, reason: str):
        self.source, self.entry, self.reason = str(source), entry, reason
        super().__init__(
            f"{self.source}: {entry}: {reason}" if entry else f"{self.source}: {reason}"
        )


@dataclass(frozen=True)
class Scene:
    """A validated description and where it lies. Build with :func:`load` or
    :func:`resolve`; :meth:`spec` gives the MJCF as an ``MjSpec`` with slipmj's sensors."""

    description: SceneFile
    path: pathlib.Path  # the description file

    @property
    def name(self) -> str:
        return self.description.name

    @property
    def model_path(self) -> pathlib.Path:
        return self.path.parent / self.description.model

    @property
    def shipped(self) -> bool:
        """The scene is one of the package's own (its files are slipmj's)."""
        return is_shipped(self.model_path)

    def fail(self, entry: str, reason: str) -> SceneError:
        return SceneError(self.path, entry, reason)

    def solver(self, contact: str) -> SolverEntry:
        solvers = self.description.solvers
        if contact not in solvers:
            raise self.fail(
                "solvers", f"no contact solver {contact!r} (this scene has {', '.join(solvers)})"
            )
        return solvers[contact]

    def files(self) -> model_files.ModelFiles:
        """Every MJCF and asset file the scene's model is compiled from, read now under
        slipmj's rules (:mod:`slipmj.gripper.model_files`)."""
        try:
            return model_files.read(self.model_path)
        except ModelError as err:
            raise self.fail("model", str(err)) from None

    def descriptions(self) -> list[pathlib.Path]:
        """The description, and the bar's where this one takes its solvers from it."""
        described = [self.path]
        if "solvers" not in self.description.model_fields_set:
            described.append(pathlib.Path(str(BAR_DESCRIPTION)))
        return described

    def model_files(self) -> list[pathlib.Path]:
        """The descriptions and every MJCF and asset file the model is compiled from, as
        read (:meth:`files`), absolute."""
        folder = self.model_path.parent
        return [*self.descriptions(), *(folder / name for name in self.files().names)]

    def digest(self) -> str:
        """SHA-256 of the descriptions and of every file the model is compiled from:
        what a stored result of this scene was computed from."""
        h = hashlib.sha256()
        for path in self.descriptions():
            try:
                h.update(read_file(path, what="a YAML scene description"))
            except (NotRegularFile, OSError) as err:
                raise self.fail("", f"cannot read the scene description ({err})") from None
        h.update(self.files().digest().encode())
        return h.hexdigest()

    def spec(self) -> mujoco.MjSpec:
        """The MJCF as an editable spec, with one netforce contact sensor per pad (pad geom
        against the object's body, world frame) that the loop reads. MuJoCo reads the
        files from slipmj's copy only; a model that did not ship with slipmj is parsed and
        compiled once in a bounded child process first (:func:`model_files.vet`)."""
        files = self.files()
        try:
            if not self.shipped:
                model_files.vet(files)
            with attached_options():
                spec = files.spec()
        except ModelError as err:
            raise self.fail("model", str(err)) from None
        d = self.description
        if spec.body(d.object.body) is None:
            raise self.fail("object.body", f"the model has no body named {d.object.body!r}")
        names = self._name_pads(spec)
        self._drive_as_asked(spec)
        for i, name in enumerate(names):
            spec.add_sensor(
                name=f"{SENSOR_PREFIX}{i}",
                type=mujoco.mjtSensor.mjSENS_CONTACT,
                objtype=mujoco.mjtObj.mjOBJ_GEOM,
                objname=name,
                reftype=mujoco.mjtObj.mjOBJ_BODY,
                refname=d.object.body,
                intprm=[_CONTACT_DATA, _NETFORCE, 1],
            )
        # every other geom that could touch the object: a contact of one of them is
        # reported (its friction is the model's own, not slipmj's law)
        for j, geom in enumerate(_stray_candidates(spec, names, d.object.body)):
            if not geom.name:
                geom.name = f"{STRAY_PREFIX}{j}"
            spec.add_sensor(
                name=f"{STRAY_SENSOR_PREFIX}{j}",
                type=mujoco.mjtSensor.mjSENS_CONTACT,
                objtype=mujoco.mjtObj.mjOBJ_GEOM,
                objname=geom.name,
                reftype=mujoco.mjtObj.mjOBJ_BODY,
                refname=d.object.body,
                intprm=[_FOUND, 0, 1],
            )
        joint = spec.joint(d.object.joint)
        if joint is not None and joint.type == mujoco.mjtJoint.mjJNT_FREE:
            # a free object: each pad's contacts one by one (contact frame), so that the
            # stuck test can see every contact's whole cone use, twist included
            for i, name in enumerate(names):
                spec.add_sensor(
                    name=f"{CONE_PREFIX}{i}",
                    type=mujoco.mjtSensor.mjSENS_CONTACT,
                    objtype=mujoco.mjtObj.mjOBJ_GEOM,
                    objname=name,
                    reftype=mujoco.mjtObj.mjOBJ_BODY,
                    refname=d.object.body,
                    intprm=[_FOUND_FORCE_TORQUE, 0, CONE_SLOTS],
                )
        # a user sensor of the acceleration stage, so that MuJoCo calls mjcb_sensor once a
        # step after the contact forces are known (slipmj.gripper.callback uses it)
        spec.add_sensor(
            name=USER_SENSOR,
            type=mujoco.mjtSensor.mjSENS_USER,
            dim=1,
            needstage=mujoco.mjtStage.mjSTAGE_ACC,
        )
        return spec

    def pad_names(self) -> list[str]:
        """Each pad's geom name in slipmj's copy of the model (an unnamed pad, given by
        its body and index, is named ``slipmj_pad_<i>`` there)."""
        return [
            p.geom if p.geom is not None else f"{PAD_NAME_PREFIX}{i}"
            for i, p in enumerate(self.description.pads)
        ]

    def _name_pads(self, spec: mujoco.MjSpec) -> list[str]:
        """Checks each pad exists in ``spec`` and names the unnamed ones."""
        for i, pad in enumerate(self.description.pads):
            if pad.geom is not None:
                if spec.geom(pad.geom) is None:
                    raise self.fail(f"pads[{i}].geom", f"the model has no geom named {pad.geom!r}")
                continue
            body = spec.body(pad.body)
            if body is None:
                raise self.fail(f"pads[{i}].body", f"the model has no body named {pad.body!r}")
            geoms = body.geoms
            assert pad.index is not None  # the entry's validator: body and index together
            if pad.index >= len(geoms):
                raise self.fail(
                    f"pads[{i}].index",
                    f"body {pad.body!r} has {len(geoms)} geoms (index 0 to {len(geoms) - 1})",
                )
            geom = geoms[pad.index]
            if geom.name:
                raise self.fail(
                    f"pads[{i}]", f"that geom is named {geom.name!r}: give geom: {geom.name}"
                )
            geom.name = f"{PAD_NAME_PREFIX}{i}"
        return self.pad_names()

    def _drive_as_asked(self, spec: mujoco.MjSpec) -> None:
        """``drive: force``: the actuator becomes a force actuator (slipmj.gripper.drive)."""
        for i, entry in enumerate(self.description.grip):
            actuator = spec.actuator(entry.actuator)
            if actuator is None:
                raise self.fail(
                    f"grip[{i}].actuator", f"the model has no actuator named {entry.actuator!r}"
                )
            if entry.drive == "force":
                try:
                    drive.to_force_actuator(actuator)
                except drive.LawError as err:
                    raise self.fail(
                        f"grip[{i}].drive", f"actuator {entry.actuator!r}: {err}"
                    ) from None


@contextlib.contextmanager
def attached_options():
    """Hides the Python warning MuJoCo gives when an attached model's own options (its
    integrator, impratio) differ from the scene's: the scene's win, as they must (they are
    slipmj's contact recipe), and ``slipmj import`` says so once."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"Attach conflict", category=UserWarning)
        yield


def _stray_candidates(spec: mujoco.MjSpec, pads: list[str], body: str) -> list:
    """The spec's geoms, other than the pads and the object's own, that MuJoCo's contact
    filter (contype / conaffinity, or an explicit pair) lets touch a geom of ``body``."""
    held = spec.body(body).geoms
    ends = [(g.contype, g.conaffinity) for g in held]
    names = {g.name for g in held if g.name}
    paired = set()
    for pair in spec.pairs:
        if pair.geomname1 in names:
            paired.add(pair.geomname2)
        if pair.geomname2 in names:
            paired.add(pair.geomname1)
    found = []
    for geom in spec.geoms:
        if geom.parent.name == body or (geom.name and geom.name in pads):
            continue
        touches = any((geom.contype & aff) or (con & geom.conaffinity) for con, aff in ends)
        if touches or (geom.name and geom.name in paired):
            found.append(geom)
    return found


# contact sensor intprm: data bits (found = 1, force = 2, torque = 4), reduce (none = 0,
# netforce = 3), num
_FOUND = 1
_CONTACT_DATA = 1 | 2
_NETFORCE = 3
_FOUND_FORCE_TORQUE = 1 | 2 | 4


def is_shipped(path: str | pathlib.Path) -> bool:
    """``path`` lies in the package's own models (``slipmj/models``)."""
    try:
        pathlib.Path(path).resolve().relative_to(pathlib.Path(str(MODELS)).resolve())
    except (ValueError, OSError):
        return False
    return True


def load(path: str | pathlib.Path) -> Scene:
    """Reads and validates a description file (YAML). Raises SceneError (one line)."""
    path = pathlib.Path(path)
    try:  # a regular file, bounded, read with the experiment files' limits
        raw = yaml.load(
            read_text(path, what="a YAML scene description"),  # noqa: S506
            Loader=BoundedLoader,
        )
    except NotRegularFile as err:
        raise SceneError(path, "", err.reason) from None
    except Refused as err:  # an alias bomb, deep nesting, a duplicate key, a huge integer
        raise SceneError(path, "", str(err)) from None
    except UnicodeDecodeError as err:
        raise SceneError(path, "", f"not UTF-8 text (byte {err.start})") from None
    except OSError as err:
        raise SceneError(path, "", f"cannot read the scene description ({err.strerror})") from None
    except yaml.YAMLError as err:
        raise SceneError(path, "", f"not valid YAML ({str(err).splitlines()[0]})") from None
    if not isinstance(raw, dict):
        raise SceneError(path, "", "expected a mapping of the scene's fields")
    try:
        description = SceneFile.model_validate(raw)
    except ValidationError as err:
        first = err.errors()[0]
        entry = ".".join(str(p) for p in first["loc"])
        reason = first["msg"]
        if first["type"] == "extra_forbidden":
            reason = "unknown key (docs/scenes.md lists the fields)"
        raise SceneError(path, entry, reason) from None
    return Scene(description, path)


@functools.lru_cache(maxsize=1)
def shipped() -> dict[str, pathlib.Path]:
    """Short name -> description file of every scene shipped in ``slipmj/models``."""
    found: dict[str, pathlib.Path] = {}
    for folder in sorted(pathlib.Path(str(MODELS)).iterdir()):
        for path in sorted(folder.glob("*.yaml")):
            found[load(path).name] = path
    return found


def resolve(scene: str | pathlib.Path | Scene | None) -> Scene:
    """A Scene from a short name, a description file or its MJCF (the description beside
    it: ``scene.xml`` -> ``scene.yaml``), or None for the default bar scene."""
    if isinstance(scene, Scene):
        return scene
    if scene is None:
        scene = DEFAULT_SCENE
    text = str(scene)
    names = shipped()
    if text in names:
        return _load_cached(str(names[text]))
    path = pathlib.Path(text)
    if path.suffix.lower() == ".xml":
        beside = path.with_suffix(".yaml")
        if not beside.exists():
            raise SceneError(path, "", f"no scene description beside it (expected {beside})")
        path = beside
    if not path.exists():
        raise SceneError(
            path,
            "",
            f"no such scene description, and not a shipped scene (shipped: {', '.join(names)})",
        )
    return load(path)


@functools.lru_cache(maxsize=16)
def _load_cached(path: str) -> Scene:
    return load(path)


# -- what is computed from the compiled model --


@dataclass(frozen=True)
class SceneIndex:
    """Addresses and directions of one compiled scene (resolved once, checked on the way).

    Attributes:
      scene: the description.
      free: the object is on a free joint (else a slide joint).
      object_body: its body id; obj_qpos, obj_dof: its joint's qpos / dof address.
      direction: the slip direction, world unit vector ``(3,)``.
      slide_sign: slide joint: +1 or -1, its axis on the slip direction (free: 1).
      start_pos, start_quat: free joint: the object's pose at the keyframe.
      pad_weights: free joint: the pads' mean velocity on the slip direction as weights
        on ``qvel``, ``(nv,)`` (zeros when the pads cannot move along the slip).
      grip, shares: the grip actuators and their shares of the total normal force.
      grip_max: the largest total normal force the actuators can apply, N.
      pad_geoms, pad_sensor_adr: the pads and the sensordata address of each pad's
        netforce sensor (force x, y, z in the world frame).
      pad_normals: ``(npad, 3)`` each pad's contact normal, from pad into the object.
      pairs: pair ids of every pad contact (``contacts: pairs``), else ().
      slip_index: which of a pair's tangential coefficients (0 or 1) lies along the slip.
      lifted: the coefficient across the slip is raised (``cross_slip_friction: lifted``).
      finger_qpos, finger_dof: the joints that move the pads.
      usable_slip: slip (m) at which the object's trailing end passes the pads.
      keyframe: the keyframe id.
      impratio, impratio_stuck: the contact solver's impratio while sliding and stuck
        (None: never changed).
      noslip_sliding, noslip_near_stop: the noslip sweeps' cap on ordinary steps and on
        the steps that may stop the object (None: the model's, never changed).
    """

    scene: Scene
    free: bool
    object_body: int
    obj_qpos: int
    obj_dof: int
    direction: np.ndarray
    slide_sign: float
    start_pos: np.ndarray
    start_quat: np.ndarray
    pad_weights: np.ndarray
    grip: tuple[int, ...]
    shares: tuple[float, ...]
    grip_max: float
    pad_geoms: tuple[int, ...]
    pad_sensor_adr: tuple[int, ...]
    pad_normals: np.ndarray
    pairs: tuple[int, ...]
    slip_index: int
    lifted: bool
    finger_qpos: tuple[int, ...]
    finger_dof: tuple[int, ...]
    usable_slip: float
    keyframe: int
    impratio: float
    impratio_stuck: float | None = None
    noslip_sliding: int | None = None
    noslip_near_stop: int | None = None
    object_geoms: tuple[int, ...] = field(default=())
    contact_points: tuple[int, ...] = field(default=())  # per pad, at the settled keyframe
    #: per tactile sensor: (sensordata address, taxel count); its data are the taxels'
    #: depths, then |v . y|, then |v . z| of the sensor geom's frame (3 blocks of count)
    tactile: tuple[tuple[int, int], ...] = field(default=())
    #: per tactile sensor: which of its two speed channels (0: the geom's y, 1: its z) lies
    #: along the slip (the other must be across it)
    tactile_channel: tuple[int, ...] = field(default=())
    #: free object: each pad's per-contact sensor address (CONE_SLOTS slots of 7)
    cone_sensor_adr: tuple[int, ...] = field(default=())
    #: the grip actuators' laws (slipmj.gripper.drive), in ``grip`` order
    laws: tuple[drive.ActuatorLaw, ...] = field(default=())
    #: the force map at the settled keyframe (slipmj.gripper.force_map), and None where it
    #: is the identity (the actuators' force, shared out, is the pads' total normal force,
    #: and each is a plain force actuator lagged by MuJoCo: runs use ctrl = share x force)
    force_map: fm.ForceMap | None = None
    #: the force map as computed, identity or not (what ``slipmj scenes`` shows)
    computed_map: fm.ForceMap | None = None
    pad_frames: fm.PadFrames | None = None
    #: the least total normal force the actuators can apply at the keyframe, N
    grip_min: float = 0.0
    #: the grip actuators' lengths ``(ngrip,)`` and transmissions ``(ngrip, nv)`` at the
    #: keyframe, and each dof's qpos address (-1: not a hinge or slide), for a servo's
    #: length ``L0 + M0 (q - q0)`` (exact for joint and fixed-tendon transmissions)
    length0: np.ndarray | None = None
    moment0: np.ndarray | None = None
    dof_qpos: np.ndarray | None = None
    qpos_key: np.ndarray | None = None
    #: the keyframe's pose with the pads just touching the object (``(nq,)``): where a
    #: lag run that starts from zero force puts the fingers at t = 0
    touch_qpos: np.ndarray | None = None
    #: per geom other than the pads that could touch the object: (sensordata address of
    #: its contact count with the object, how messages name it)
    strays: tuple[tuple[int, str], ...] = field(default=())
    #: each pad body's mass, kg (what ``slipmj scenes`` shows as the finger masses)
    finger_masses: tuple[float, ...] = field(default=())
    #: how long the load check's squeezes took to settle (s): a run settles its grasp
    #: before t = 0 at least this long (slipmj.gripper.loop)
    settle_time: float = 0.0
    #: how fast the force map changes as the pads open (1/m, relative): a run recomputes a
    #: simulation's map at its pose once its pads have moved far enough to change it by
    #: more than slipmj.gripper.stepping.MAP_TOL
    map_sensitivity: float = 0.0
    pad_rows: np.ndarray | None = None  # (npad, nv): each pad's normal motion per dof

    @property
    def mapped(self) -> bool:
        """Runs drive the actuators through the force map (it is not the identity)."""
        return self.force_map is not None

    @property
    def pads_move_along_slip(self) -> bool:
        return bool(np.any(self.pad_weights != 0.0))

    @classmethod
    def of(
        cls,
        model: mujoco.MjModel,
        scene: Scene,
        *,
        check: bool = True,
        impratio_stuck: float | None = None,
    ) -> SceneIndex:
        return _resolve_index(model, scene, check, impratio_stuck)


def _id(scene: Scene, model, objtype, name: str, entry: str) -> int:
    i = mujoco.mj_name2id(model, objtype, name)
    if i < 0:
        raise scene.fail(entry, f"the model has no {objtype.name[6:].lower()} named {name!r}")
    return i


def _snap(v: np.ndarray) -> np.ndarray:
    """A unit vector with round-off components (below AXIS_TOL) set to exactly 0, so that
    a direction along a world axis reads one column exactly."""
    v = np.where(np.abs(v) < AXIS_TOL, 0.0, v)
    return v / np.linalg.norm(v)


def geom_extent(model, data, g: int, d: np.ndarray) -> tuple[float, float]:
    """(min, max) of ``p . d`` over the points p of geom ``g`` (world frame), m.

    Exact for boxes, spheres, capsules, cylinders and ellipsoids, and for meshes (their
    vertices); other types use their bounding box."""
    c = data.geom_xpos[g] @ d
    axes = data.geom_xmat[g].reshape(3, 3)  # columns: the geom's local axes in the world
    local = axes.T @ d  # d in the geom's frame
    s = model.geom_size[g]
    kind = mujoco.mjtGeom(int(model.geom_type[g]))
    t = mujoco.mjtGeom
    if kind == t.mjGEOM_SPHERE:
        r = s[0]
    elif kind == t.mjGEOM_CAPSULE:
        r = s[1] * abs(local[2]) + s[0]
    elif kind == t.mjGEOM_CYLINDER:
        r = s[1] * abs(local[2]) + s[0] * math.sqrt(max(0.0, 1.0 - local[2] ** 2))
    elif kind == t.mjGEOM_ELLIPSOID:
        r = float(np.sqrt(np.sum((s * local) ** 2)))
    elif kind == t.mjGEOM_BOX:
        r = float(np.sum(s * np.abs(local)))
    elif kind == t.mjGEOM_MESH and model.geom_dataid[g] >= 0:
        m = model.geom_dataid[g]
        start, count = model.mesh_vertadr[m], model.mesh_vertnum[m]
        vert = model.mesh_vert[start : start + count]  # in the geom's frame
        proj = vert @ local
        return float(c + proj.min()), float(c + proj.max())
    else:  # plane, hfield, sdf: the geom's bounding box (centre, half-sizes, local frame)
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        mid = c + centre @ local
        r = float(np.sum(half * np.abs(local)))
        return float(mid - r), float(mid + r)
    return float(c - r), float(c + r)


def _collides(model, g: int) -> bool:
    return bool(model.geom_contype[g] or model.geom_conaffinity[g])


def _near_stop_cap(cap: int, solver: SolverEntry) -> int | None:
    """The noslip cap on a free object's near-stop steps for a model whose cap is ``cap``:
    the scene's ``noslip_iterations_near_stop`` times ``cap / noslip_iterations`` where
    that is a whole number, else None (another solver: the model's cap throughout)."""
    near, base = solver.noslip_iterations_near_stop, solver.noslip_iterations
    if near is None or base <= 0 or cap % base != 0 or cap == 0:
        return None
    return near * (cap // base)


def _resolve_index(model, scene: Scene, check: bool, impratio_stuck) -> SceneIndex:
    d = scene.description
    obj = mujoco.mjtObj
    body = _id(scene, model, obj.mjOBJ_BODY, d.object.body, "object.body")
    joint = _id(scene, model, obj.mjOBJ_JOINT, d.object.joint, "object.joint")
    if model.jnt_bodyid[joint] != body:
        raise scene.fail(
            "object.joint", f"joint {d.object.joint!r} does not move body {d.object.body!r}"
        )
    jtype = int(model.jnt_type[joint])
    if jtype not in (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_FREE)):
        raise scene.fail(
            "object.joint",
            f"expected a slide joint or a free joint, got a "
            f"{mujoco.mjtJoint(jtype).name[6:].lower()} joint",
        )
    free = jtype == int(mujoco.mjtJoint.mjJNT_FREE)
    key = _id(scene, model, obj.mjOBJ_KEY, d.keyframe, "keyframe")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_forward(model, data)
    qadr, dadr = int(model.jnt_qposadr[joint]), int(model.jnt_dofadr[joint])

    # slip direction
    if d.slip == "joint":
        if free:
            raise scene.fail(
                "slip", "a free object has no slide axis: give a world unit vector, e.g. [0, 0, -1]"
            )
        direction = _snap(np.array(data.xaxis[joint], float))
    else:
        v = np.array(d.slip, float)
        if not abs(np.linalg.norm(v) - 1.0) < 1e-6:
            raise scene.fail(
                "slip", f"expected a unit vector, got {list(d.slip)} (norm {np.linalg.norm(v):.6g})"
            )
        direction = _snap(v)
    sign = 1.0
    if not free:
        along = float(np.dot(data.xaxis[joint], direction))
        if abs(abs(along) - 1.0) > AXIS_TOL:
            raise scene.fail(
                "slip",
                f"the slide joint {d.object.joint!r} moves along "
                f"{np.round(data.xaxis[joint], 6).tolist()}, not along the slip "
                f"{direction.tolist()}",
            )
        sign = 1.0 if along > 0 else -1.0
    g = np.array(model.opt.gravity, float)
    if np.linalg.norm(g) > 0 and abs(np.dot(g / np.linalg.norm(g), direction) - 1.0) > AXIS_TOL:
        raise scene.fail(
            "slip",
            f"the model's gravity {g.tolist()} does not point along the "
            f"slip {direction.tolist()}: the load that slips the object is m g "
            "along the slip",
        )

    # pads and their contacts
    pad_geoms = tuple(
        _id(scene, model, obj.mjOBJ_GEOM, name, f"pads[{i}].geom")
        for i, name in enumerate(scene.pad_names())
    )
    object_geoms = tuple(int(i) for i in np.flatnonzero(model.geom_bodyid == body))
    for i, gid in enumerate(pad_geoms):
        if model.geom_bodyid[gid] == body:
            raise scene.fail(f"pads[{i}].geom", "a pad cannot be a geom of the held object")
    pairs: list[int] = []
    if d.contacts == "pairs":
        if d.pad_contact is not None:
            raise scene.fail(
                "pad_contact", "expected only with contacts: geoms (a pair carries its own)"
            )
        for i, pad in enumerate(d.pads):
            if not pad.pairs:
                raise scene.fail(f"pads[{i}].pairs", "contacts: pairs needs the pad's pairs")
            for j, name in enumerate(pad.pairs):
                pid = _id(scene, model, obj.mjOBJ_PAIR, name, f"pads[{i}].pairs[{j}]")
                ends = {int(model.pair_geom1[pid]), int(model.pair_geom2[pid])}
                if pad_geoms[i] not in ends or not (ends - {pad_geoms[i]}) <= set(object_geoms):
                    raise scene.fail(
                        f"pads[{i}].pairs[{j}]",
                        f"pair {name!r} does not join "
                        f"pad {pad.label()} and a geom of {d.object.body!r}",
                    )
                if model.pair_dim[pid] == 1:
                    raise scene.fail(
                        f"pads[{i}].pairs[{j}]",
                        f"pair {name!r} has condim 1: its contacts carry no friction",
                    )
                pairs.append(pid)
    else:
        for i, pad in enumerate(d.pads):
            if pad.pairs:
                raise scene.fail(f"pads[{i}].pairs", "pairs are only read with contacts: pairs")
            if model.geom_condim[pad_geoms[i]] == 1:
                raise scene.fail(
                    f"pads[{i}].geom",
                    f"geom {pad.label()} has condim 1: its contacts carry no friction",
                )
        if d.cross_slip_friction != "equal":
            raise scene.fail(
                "cross_slip_friction", "contacts: geoms have isotropic friction: expected 'equal'"
            )
    for i, name in enumerate(d.cameras):
        _id(scene, model, obj.mjOBJ_CAMERA, name, f"cameras[{i}]")
    if d.mark_site is not None:
        _id(scene, model, obj.mjOBJ_SITE, d.mark_site, "mark_site")
    tactile, channels = _tactile_sensors(scene, model, data, d, direction)

    # grip actuators
    grip = tuple(
        _id(scene, model, obj.mjOBJ_ACTUATOR, e.actuator, f"grip[{i}].actuator")
        for i, e in enumerate(d.grip)
    )
    shares = tuple(e.share for e in d.grip)
    laws = []
    for i, a in enumerate(grip):
        try:
            laws.append(drive.law_of(model, a))
        except drive.LawError as err:
            raise scene.fail(
                f"grip[{i}].actuator", f"actuator {d.grip[i].actuator!r}: {err}"
            ) from None
    tops = [
        model.actuator_ctrlrange[a, 1] if model.actuator_ctrllimited[a] else np.inf for a in grip
    ]
    grip_max = float(min(top / s for top, s in zip(tops, shares)))
    strays = []
    for j in range(model.nsensor):
        sname = model.sensor(j).name
        if sname.startswith(STRAY_SENSOR_PREFIX):
            strays.append(
                (int(model.sensor_adr[j]), _geom_label(model, int(model.sensor_objid[j])))
            )

    # sensors slipmj added (Scene.spec)
    adr = []
    for i in range(len(pad_geoms)):
        sid = mujoco.mj_name2id(model, obj.mjOBJ_SENSOR, f"{SENSOR_PREFIX}{i}")
        if sid < 0:
            raise scene.fail("", "the model was not built by Scene.spec (no pad sensors)")
        adr.append(int(model.sensor_adr[sid]) + 1)  # after "found"
    cone_adr = []
    for i in range(len(pad_geoms) if free else 0):
        sid = mujoco.mj_name2id(model, obj.mjOBJ_SENSOR, f"{CONE_PREFIX}{i}")
        if sid >= 0:
            cone_adr.append(int(model.sensor_adr[sid]))

    # joints that move the pads (the nonzero columns of their Jacobians), and how fast the
    # pads move along the slip (free objects: the slip is relative to them)
    jacp = np.zeros((3, model.nv))
    moving = np.zeros(model.nv, bool)
    weights = np.zeros(model.nv)
    for gid in pad_geoms:
        mujoco.mj_jac(model, data, jacp, None, data.geom_xpos[gid], model.geom_bodyid[gid])
        moving |= np.any(np.abs(jacp) > 0, axis=0)
        weights += (direction @ jacp) / len(pad_geoms)
    obj_dofs = set(range(dadr, dadr + (6 if free else 1)))
    finger_dofs = [i for i in np.flatnonzero(moving) if i not in obj_dofs]
    finger_joints = sorted({int(model.dof_jntid[i]) for i in finger_dofs})
    weights[list(obj_dofs)] = 0.0
    weights = np.where(np.abs(weights) < 1e-12, 0.0, weights)
    if not free and np.any(weights):
        raise scene.fail(
            "pads",
            "the pads can move along the slip: a slide object's slip is "
            "read from its joint alone; hold it with a free joint instead",
        )

    # usable slip: the object's trailing end against the pads' leading end
    reach = [
        g
        for g in object_geoms
        if _collides(model, g)
        or g in {int(x) for p in pairs for x in (model.pair_geom1[p], model.pair_geom2[p])}
    ]
    if not reach:
        raise scene.fail(
            "object.body", f"body {d.object.body!r} has no geom that can touch the pads"
        )
    trailing = min(geom_extent(model, data, g, direction)[0] for g in reach)
    pad_lead = min(geom_extent(model, data, g, direction)[0] for g in pad_geoms)
    usable = float(pad_lead - trailing)

    solver = scene.solver("noslip")
    index = SceneIndex(
        scene=scene,
        free=free,
        object_body=body,
        obj_qpos=qadr,
        obj_dof=dadr,
        direction=direction,
        slide_sign=sign,
        start_pos=np.array(data.qpos[qadr : qadr + 3]) if free else np.zeros(3),
        start_quat=np.array(data.qpos[qadr + 3 : qadr + 7]) if free else np.zeros(4),
        pad_weights=weights,
        grip=grip,
        shares=shares,
        grip_max=grip_max,
        pad_geoms=pad_geoms,
        pad_sensor_adr=tuple(adr),
        pad_normals=np.zeros((len(pad_geoms), 3)),
        pairs=tuple(pairs),
        slip_index=1,
        lifted=d.cross_slip_friction == "lifted",
        finger_qpos=tuple(int(model.jnt_qposadr[j]) for j in finger_joints),
        finger_dof=tuple(int(model.jnt_dofadr[j]) for j in finger_joints),
        usable_slip=usable,
        keyframe=key,
        impratio=float(model.opt.impratio),
        impratio_stuck=impratio_stuck if impratio_stuck is not None else solver.impratio_stuck,
        # the near-stop cap belongs to the noslip solver: only where the model has the
        # scene's cap or a whole multiple of it (the solver check's tighter solver), and
        # then as many times the scene's near-stop cap
        noslip_sliding=int(model.opt.noslip_iterations),
        noslip_near_stop=_near_stop_cap(int(model.opt.noslip_iterations), solver),
        object_geoms=tuple(reach),
        tactile=tactile,
        tactile_channel=channels,
        cone_sensor_adr=tuple(cone_adr),
        laws=tuple(laws),
        strays=tuple(strays),
        finger_masses=tuple(float(model.body_mass[model.geom_bodyid[g]]) for g in pad_geoms),
    )
    return _check_contacts(model, index) if check else index


def _geom_label(model, g: int) -> str:
    """A geom as messages name it: its name, or its place in its body if slipmj named
    it (an unnamed geom of the user's model)."""
    name = model.geom(g).name
    body = int(model.geom_bodyid[g])
    if name.startswith(STRAY_PREFIX) or name.startswith(PAD_NAME_PREFIX) or not name:
        place = g - int(model.body_geomadr[body])
        return f"geom {place} of body {model.body(body).name!r} (unnamed)"
    return f"geom {name!r} (body {model.body(body).name!r})"


def _tactile_sensors(scene: Scene, model, data, d: SceneFile, direction: np.ndarray):
    """(address, taxel count) of each named tactile sensor and which of its speed channels
    lies along the slip: the sensor geom's y or z axis (as written in the MJCF) must be the
    slip direction (its speeds are magnitudes along those axes, measured in mujoco 4.1.0;
    the plate's normal is its z, so in practice y)."""
    found, channels = [], []
    for i, name in enumerate(d.tactile):
        sid = _id(scene, model, mujoco.mjtObj.mjOBJ_SENSOR, name, f"tactile[{i}]")
        if model.sensor_type[sid] != mujoco.mjtSensor.mjSENS_TACTILE:
            raise scene.fail(f"tactile[{i}]", f"sensor {name!r} is not a tactile sensor")
        count = int(model.sensor_dim[sid]) // 3
        geom = int(model.sensor_refid[sid])  # its object is the mesh, its reference the geom
        # the channels are along the geom's axes as the MJCF places it; the compiler turned
        # the geom by its mesh's frame (mesh_quat), which is undone here
        turn = np.zeros(9)
        mujoco.mju_quat2Mat(turn, model.mesh_quat[model.geom_dataid[geom]])
        axes = np.asarray(data.geom_xmat[geom]).reshape(3, 3) @ turn.reshape(3, 3).T
        along = [abs(float(axes[:, c] @ direction)) for c in (1, 2)]
        rows = [k for k, a in enumerate(along) if abs(a - 1.0) < AXIS_TOL]
        if not rows:
            raise scene.fail(
                f"tactile[{i}]",
                f"sensor {name!r}: neither its geom's y nor z axis lies along the slip "
                f"{direction.tolist()} (its speeds are magnitudes along those axes)",
            )
        found.append((int(model.sensor_adr[sid]), count))
        channels.append(rows[0])
    return tuple(found), tuple(channels)


def _check_contacts(model, index: SceneIndex) -> SceneIndex:
    """Reads the contacts at the keyframe: every pad touches the object and no other geom
    does, the slip is tangent to every contact, the pads' normals, which pair coefficient
    lies along the slip; the force map (slipmj.gripper.force_map) and what it says about
    the linkage and each actuator; the pads just touching (the lag runs' start); then, for
    each of the pad forces ``CHECK_FRACTIONS``, the actuators driven to it for
    ``CHECK_TIME`` with the object held: the pads must press it within ``FORCE_MAP_TOL``.
    Returns the index with all of it filled in."""
    scene, d = index.scene, index.scene.description
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
    mujoco.mj_forward(model, data)
    normals, _, slip_rows = _read_contacts(data, index)
    steps = max(CHECK_STEPS, int(round(CHECK_TIME / model.opt.timestep)))
    if steps > MAX_CHECK_STEPS:  # a step this small: refused before 10^7 steps are made
        raise scene.fail(
            "keyframe",
            f"timestep {model.opt.timestep:g} s: the load check would take {steps:,} "
            f"steps (at most {MAX_CHECK_STEPS:,}): expected a timestep of at least "
            f"{CHECK_TIME / MAX_CHECK_STEPS:g} s",
        )
    _refuse_strays(data, index, f"at keyframe {d.keyframe!r}")
    frames = fm.PadFrames.of_contacts(model, data, index.pad_geoms, index.object_geoms)
    computed = fm.compute(
        model, data, frames, index.grip, _object_dofs(index), free_object=index.free
    )
    _check_map(model, index, computed)
    plain = all(
        law.filtered and law.gain == 1.0 and law.bias == (0.0, 0.0, 0.0) for law in index.laws
    )
    identity = plain and computed.is_identity(index.shares, index.direction)
    moments = fm.dense_moments(model, data)[list(index.grip)]
    lengths = np.array([data.actuator_length[a] for a in index.grip])
    grip = drive.GripDrive(index.laws, index.shares, computed, 1, index.direction)
    low, high = (float(x[0]) for x in grip.limits(lengths[None]))
    if not high > 1e-9:
        entry = "grip[0].actuator" if len(index.grip) == 1 else "grip"
        names = ", ".join(repr(e.actuator) for e in d.grip)
        laws = "; ".join(law.describe() for law in index.laws)
        raise scene.fail(
            entry,
            f"actuator {names} does not squeeze within its range ({laws}) at keyframe "
            f"{d.keyframe!r}: the most the pads can be made to press is {high:.4g} N",
        )
    dof_qpos = np.full(model.nv, -1)
    for j in range(model.njnt):
        if int(model.jnt_type[j]) in HINGE_SLIDE:
            dof_qpos[model.jnt_dofadr[j]] = model.jnt_qposadr[j]
    index = _replace(
        index,
        pad_normals=normals,
        slip_index=slip_rows.pop() if slip_rows else 1,
        pad_frames=frames,
        computed_map=computed,
        force_map=None if identity else computed,
        # the identity keeps the ctrlrange's top, as runs always had it
        grip_max=index.grip_max if identity else high,
        grip_min=low,
        length0=lengths,
        moment0=moments,
        dof_qpos=dof_qpos,
        qpos_key=np.array(data.qpos),
    )
    index = _replace(index, touch_qpos=_touching_pose(model, index))
    if index.mapped:  # how fast the map moves with the pose: runs recompute it past MAP_TOL
        index = _replace(
            index, map_sensitivity=_map_sensitivity(model, index), pad_rows=_pad_rows(model, index)
        )
    top = min(high, CHECK_FORCE_TOP)
    counts, settle = _squeeze_check(model, index, [f * top for f in CHECK_FRACTIONS])
    return _replace(index, contact_points=tuple(int(c) for c in counts), settle_time=settle)


def _object_dofs(index: SceneIndex) -> range:
    return range(index.obj_dof, index.obj_dof + (6 if index.free else 1))


def _check_map(model, index: SceneIndex, computed: fm.ForceMap) -> None:
    """What the force map says cannot work, each as one line naming the cause."""
    scene, d = index.scene, index.scene.description
    key = d.keyframe
    if computed.loose:
        joints = sorted(
            {model.joint(int(model.dof_jntid[j])).name or f"dof {j}" for j in computed.loose}
        )
        raise scene.fail(
            "grip",
            f"a linkage that cannot squeeze: the grip actuators move joint(s) "
            f"{', '.join(repr(j) for j in joints)} at keyframe {key!r} and no pad, equality "
            "constraint or limit holds them",
        )
    if not computed.determined:
        raise scene.fail(
            "pads",
            f"the gripper's balance at keyframe {key!r} does not fix the pads' total normal "
            "force (pads on one link that move at different rates share it as the contacts' "
            "softness decides): list one pad per rigid pad surface",
        )
    per_x = computed.per_share(index.shares)
    scale = max(float(np.max(np.abs(computed.pad_gain))), 1e-300)
    if abs(per_x) <= 1e-9 * scale or not np.isfinite(per_x):
        raise scene.fail(
            "grip",
            f"a linkage that cannot squeeze: the grip actuators do not reach the pads at "
            f"keyframe {key!r} (total pad force per unit effort {per_x:.3g})",
        )
    sign = 1.0 if per_x > 0 else -1.0
    for j, entry in enumerate(d.grip):
        push = computed.pad_gain[:, j] * sign
        if push.sum() <= 1e-9 * scale or push.min() < -1e-9 * scale:
            raise scene.fail(
                f"grip[{j}].actuator",
                f"actuator {entry.actuator!r} does not squeeze: with the grip's squeeze it "
                "pulls pad(s) off the object (pad normal force per unit effort "
                f"{np.round(push, 6).tolist()} at keyframe {key!r})",
            )


def _refuse_strays(data, index: SceneIndex, when: str) -> None:
    """Any contact of the object with a geom that is not a listed pad: one line."""
    scene, d = index.scene, index.scene.description
    pads, objects = set(index.pad_geoms), set(index.object_geoms)
    model = data.model
    for c in data.contact[: data.ncon]:
        g1, g2 = int(c.geom[0]), int(c.geom[1])
        other = g2 if g1 in objects else g1 if g2 in objects else None
        if other is None or other in pads or other in objects:
            continue
        raise scene.fail(
            "pads",
            f"{_geom_label(model, other)} touches {d.object.body!r} {when} but is not a "
            "listed pad (its friction would be the model's own, not slipmj's law): list it "
            "under pads, or move it off the object",
        )


def _pad_motion(model, data, index: SceneIndex, outward: np.ndarray, fixed) -> np.ndarray:
    """The least motion of the gripper's joints (``(nv,)``, none of ``fixed``) that moves
    each pad ``outward[k]`` m away from the object along its normal and keeps the
    equality constraints and active limits closed (``data`` after ``mj_forward``)."""
    frames = index.pad_frames
    assert frames is not None  # filled in by the checks before this is called
    jacp = np.zeros((3, model.nv))
    points, normals = frames.world(data)
    rows = []
    for k, b in enumerate(frames.body):
        mujoco.mj_jac(model, data, jacp, None, points[k], b)
        rows.append(normals[k] @ jacp)
    efc = fm._dense_efc(model, data)
    keep = efc[np.isin(data.efc_type, fm._CONSTRAINT_ROWS)]
    system = np.vstack([np.array(rows), keep])
    system[:, sorted(fixed)] = 0.0
    target = np.concatenate([-np.asarray(outward, float), np.zeros(keep.shape[0])])
    return np.linalg.lstsq(system, target, rcond=None)[0]


def _touching_pose(model, index: SceneIndex) -> np.ndarray:
    """The keyframe's pose with every pad just touching the object, at rest: slipmj's
    finger springs at their rest length, then the gripper's joints moved, the least they
    must be within the constraints, until no pad penetrates (a few linear steps)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
    springs = [j for j in range(model.njnt) if model.joint(j).name.startswith(SPRING_PREFIX)]
    for j in springs:
        data.qpos[model.jnt_qposadr[j]] = 0.0
    fixed = {int(model.jnt_dofadr[j]) for j in springs} | set(_object_dofs(index))
    pads = {g: i for i, g in enumerate(index.pad_geoms)}
    objects = set(index.object_geoms)
    for _ in range(6):
        mujoco.mj_forward(model, data)
        depth = np.zeros(len(pads))
        for c in data.contact[: data.ncon]:
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            k = pads.get(g1) if g2 in objects else pads.get(g2) if g1 in objects else None
            if k is not None:
                depth[k] = max(depth[k], -float(c.dist))
        if np.all(depth <= 1e-13):
            break
        mujoco.mj_integratePos(model, data.qpos, _pad_motion(model, data, index, depth, fixed), 1.0)
    return np.array(data.qpos)


def _pad_rows(model, index: SceneIndex) -> np.ndarray:
    """Each pad's motion along its normal per unit of each dof at the keyframe, ``(npad,
    nv)`` (zero on the object's dofs)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
    mujoco.mj_forward(model, data)
    frames = index.pad_frames
    assert frames is not None  # filled in by the checks before this is called
    jacp = np.zeros((3, model.nv))
    points, normals = frames.world(data)
    rows = np.zeros((len(points), model.nv))
    for k, b in enumerate(frames.body):
        mujoco.mj_jac(model, data, jacp, None, points[k], b)
        rows[k] = normals[k] @ jacp
    rows[:, list(_object_dofs(index))] = 0.0
    return rows


#: The pads' opening (m) over which the force map's change with the pose is measured.
MAP_PROBE = 1e-4  # (m)


def _map_sensitivity(model, index: SceneIndex) -> float:
    """How fast the force map changes as the pads open (1/m): the larger relative change
    of its gain and of its offset (against the check's largest force) between the
    keyframe and the pose with the pads ``MAP_PROBE`` further out."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
    mujoco.mj_forward(model, data)
    before = index.computed_map
    assert before is not None and index.pad_frames is not None  # the checks fill them in
    dq = _pad_motion(
        model, data, index, np.full(len(index.pad_geoms), MAP_PROBE), set(_object_dofs(index))
    )
    mujoco.mj_integratePos(model, data.qpos, dq, 1.0)
    after = fm.compute(
        model, data, index.pad_frames, index.grip, _object_dofs(index), free_object=index.free
    )
    gain = before.per_share(index.shares)
    change = abs(after.per_share(index.shares) - gain) / abs(gain)
    force = max(min(index.grip_max, CHECK_FORCE_TOP), 1e-9)
    change = max(change, abs(after.offset - before.offset) / force)
    return change / MAP_PROBE


def _squeeze_check(model, index: SceneIndex, totals) -> tuple[np.ndarray, float]:
    """Drives the actuators to press each of ``totals`` N (the force map), each from the
    keyframe with the object held still and weightless (and slipmj's finger springs
    deflected for it, as a run starts), until the pads' measured force has matched the
    map's for ``CHECK_STEADY`` steps (at least ``CHECK_TIME``, at most ``CHECK_MAX_TIME``);
    refuses a model whose pads then press otherwise. Returns the contact points per pad at
    the last force and the longest time a force took to settle (s): a linkage rings for a
    while after its force is set."""
    d = index.scene.description
    springs = compliance.Springs.of(model, index.grip, index.shares)
    grip = drive.GripDrive(index.laws, index.shares, index.computed_map, 1, index.direction)
    dt = float(model.opt.timestep)
    least = max(CHECK_STEPS, int(round(CHECK_TIME / dt)))
    most = max(least, int(round(CHECK_MAX_TIME / dt)))
    servo = any(not law.filtered for law in index.laws)
    longest = 0.0
    data = mujoco.MjData(model)
    for total in totals:
        mujoco.mj_resetDataKeyframe(model, data, index.keyframe)
        data.act[:] = 0.0
        if springs:
            qpos = np.array(data.qpos)[None]
            compliance.preload(qpos, springs, np.array([total]))
            data.qpos[:] = qpos[0]
        # the object's weight carried for it: the pads only squeeze (a check force too
        # small to hold the object must not make it slide, which would shake the pads)
        data.xfrc_applied[index.object_body, :3] = -model.body_mass[index.object_body] * np.asarray(
            model.opt.gravity
        )
        mujoco.mj_forward(model, data)
        loads = np.zeros((1, len(index.pad_geoms)))
        steady = 0
        measured = applied = 0.0
        for k in range(1, most + 1):
            _hold(model, data, index)
            if servo:  # its target follows its length and velocity now
                mujoco.mj_fwdPosition(model, data)
                mujoco.mj_fwdVelocity(model, data)
            efforts = grip.efforts(np.array([total]), loads)[0]
            for law, e in zip(index.laws, efforts):
                a = law.actuator
                length, velocity = data.actuator_length[a], data.actuator_velocity[a]
                x = law.ctrl_for(e, 0.0, 0.0) if law.filtered else law.ctrl_for(e, length, velocity)
                data.ctrl[a] = x
                if law.act_adr >= 0:
                    data.act[law.act_adr] = x  # charged: no lag in the check
            mujoco.mj_step(model, data)
            loads = _pad_loads(data, index)[None]
            measured = sum(
                abs(float(data.sensordata[a : a + 3] @ n))
                for a, n in zip(index.pad_sensor_adr, index.pad_normals)
            )
            forces = np.array([[data.actuator_force[a] for a in index.grip]])
            applied = float(grip.total(forces, loads)[0])
            close = abs(measured - applied) <= FORCE_MAP_TOL * max(applied, 1e-9)
            steady = steady + 1 if close else 0
            if k >= least and steady >= CHECK_STEADY:
                longest = max(longest, (k - CHECK_STEADY) * dt)
                break
        else:
            _refuse_mismatch(model, data, index, measured, applied)
    _hold(model, data, index)
    mujoco.mj_forward(model, data)
    _refuse_strays(data, index, f"squeezed at {totals[-1]:.4g} N at keyframe {d.keyframe!r}")
    _, counts, _ = _read_contacts(data, index, when="squeezed at")
    return counts, longest


def _refuse_mismatch(model, data, index: SceneIndex, measured: float, applied: float) -> None:
    """The load check's refusal, naming the likeliest cause (a pad that lost the object,
    as at a step too large for the grasp to settle, says so first)."""
    d = index.scene.description
    _read_contacts(data, index, when="squeezed at")
    friction = [
        model.joint(int(model.dof_jntid[j])).name
        for j in range(model.nv)
        if model.dof_frictionloss[j] > 0 and j not in _object_dofs(index)
    ]
    across = 0.0  # the pads' friction across the slip (their sweep, held by the object)
    for a, n in zip(index.pad_sensor_adr, index.pad_normals):
        f = np.array(data.sensordata[a : a + 3])
        t = f - (f @ n) * n - (f @ index.direction) * index.direction
        across += float(np.linalg.norm(t))
    if friction:
        cause = (
            f"joint(s) {', '.join(repr(n) for n in friction)} have frictionloss, which takes "
            "part of the actuators' force"
        )
    elif across > FORCE_MAP_TOL * max(measured, applied):
        cause = (
            f"the pads' friction across the slip ({across:.3g} N in all) holds the linkage "
            "where the pads sweep along the object: they press what that friction locks in, "
            "not what the actuators give (this contact solver holds the sweep; another may not)"
        )
    else:
        cause = (
            "the transmission is not what the model's balance says (gear, tendon "
            "coefficients, soft constraints)"
        )
    raise index.scene.fail(
        "grip",
        f"driven to press {applied:.6g} N in total at keyframe {d.keyframe!r}, the pads "
        f"press {measured:.6g} N after {CHECK_MAX_TIME:g} s: {cause}",
    )


def _pad_loads(data, index: SceneIndex) -> np.ndarray:
    """Each pad's friction on the object along the slip (N, ``(npad,)``), from its
    contact sensor."""
    return np.array(
        [float(data.sensordata[a : a + 3] @ index.direction) for a in index.pad_sensor_adr]
    )


def _read_contacts(data, index: SceneIndex, when: str = "at"):
    """(normals ``(npad, 3)``, contact points per pad, the set of pair coefficient indices
    along the slip) of the pad-object contacts in ``data``; refuses what cannot work."""
    scene, d = index.scene, index.scene.description
    normals = np.zeros((len(index.pad_geoms), 3))
    counts = np.zeros(len(index.pad_geoms), int)
    slip_rows: set[int] = set()
    direction = index.direction
    for i, k, sign in fm.pad_contacts(data, index.pad_geoms, index.object_geoms):
        c = data.contact[i]
        frame = np.asarray(c.frame).reshape(3, 3)  # rows: normal (geom1 -> geom2), t1, t2
        if c.dim == 1:
            raise scene.fail(f"pads[{k}].geom", "its contacts have condim 1: no friction")
        if abs(frame[0] @ direction) > AXIS_TOL:
            raise scene.fail(
                "slip",
                f"the slip {direction.tolist()} is not tangent to pad "
                f"{d.pads[k].label()}'s contact (normal "
                f"{np.round(frame[0], 6).tolist()})",
            )
        if index.lifted:
            rows = [r for r in (1, 2) if abs(abs(frame[r] @ direction) - 1.0) < AXIS_TOL]
            if not rows:
                raise scene.fail(
                    "cross_slip_friction",
                    f"'lifted' needs a contact tangent "
                    f"along the slip; pad {d.pads[k].label()}'s are "
                    f"{np.round(frame[1:], 6).tolist()}",
                )
            slip_rows.add(rows[0] - 1)
        normals[k] += sign * frame[0]
        counts[k] += 1
    for k, n in enumerate(counts):
        if n == 0:
            # Past the packaged 1 ms step the step is the likely cause (the grasp holds up
            # to 0.05 s steps, loses its pads from 0.1 s on, measured): name it and --dt.
            step = float(data.model.opt.timestep)
            hint = (
                f" at timestep {step:g} s: the step may be too large for the grasp to "
                "settle; give a smaller timestep (--dt, an experiment's dt)"
                if step > 1e-3
                else ""
            )
            raise scene.fail(
                f"pads[{k}].geom",
                f"pad {d.pads[k].label()} does not touch "
                f"{d.object.body!r} {when} keyframe {d.keyframe!r}{hint}",
            )
    if len(slip_rows) > 1:
        raise scene.fail(
            "cross_slip_friction",
            "the pads' contact frames put the slip on "
            "different tangents; one pair coefficient cannot hold both",
        )
    return np.array([_snap(n) for n in normals]), counts, slip_rows


def _replace(index: SceneIndex, **changes) -> SceneIndex:
    import dataclasses

    return dataclasses.replace(index, **changes)


def _hold(model, data, index: SceneIndex) -> None:
    """Keeps the object at its keyframe pose, at rest (for the load check)."""
    if index.free:
        data.qpos[index.obj_qpos : index.obj_qpos + 3] = index.start_pos
        data.qpos[index.obj_qpos + 3 : index.obj_qpos + 7] = index.start_quat
        data.qvel[index.obj_dof : index.obj_dof + 6] = 0.0
    else:
        data.qvel[index.obj_dof] = 0.0
