"""A scenario's model directives loaded into a MultibodyPlant
(ProcessDirectives), for the simulated plant and the controller model of every
kind: Drake's ProcessModelDirectives, or each model parsed from its file's
text when that gives the same plant (_add_models_from_text: ~1 ms instead of
~57 ms for an SDF file), after an optional edit of the directives."""

import re
import tempfile
from pathlib import Path

from pydrake.math import RigidTransform
from pydrake.multibody.parsing import LoadModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, ScopedName

from impact_drake.meshes import EnsurePandaMeshes
from impact_drake.paths import PACKAGE_XML
from impact_drake.scenario import ScenarioError, resolve_model_path


def ProcessDirectives(plant, directives_url, edit=None):
    """Loads `directives_url` into `plant`, after `edit(directives, parser,
    directory)` (when given) has changed the loaded ModelDirectives in place;
    `directory` is a temporary directory for edited model files, removed
    afterwards. ScenarioError naming the file."""
    path = resolve_model_path(directives_url)
    EnsurePandaMeshes()
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    try:
        directives = LoadModelDirectives(str(path))
    except RuntimeError as error:
        raise ScenarioError(f"directives '{directives_url}' is not a Drake model "
                            f"directives (*.dmd.yaml) file: {error}") from None
    with tempfile.TemporaryDirectory(prefix="impact_drake_models_") as directory:
        if edit is not None:
            edit(directives, parser, Path(directory))
        try:
            if not _add_models_from_text(directives, plant, parser):
                ProcessModelDirectives(directives, plant, parser)
        except RuntimeError as error:
            message = str(error).removeprefix("error: ")
            raise ScenarioError(f"directives '{directives_url}': {message}") from None


#: The URIs a model file can refer to (URDF filename attributes, SDF <uri>)
#: and the absolute kinds, which resolve the same from the file's text.
_MODEL_URI = re.compile(r'filename\s*=\s*"([^"]*)"|<uri>([^<]*)</uri>')
_ABSOLUTE_URI = ("package://", "file://")


def _model_text(parser: Parser, url: str) -> tuple[str, str] | None:
    """(text, "sdf" or "urdf") of the model file at `url` when parsing its text
    gives what parsing the file does: no <include> and only absolute URIs.
    None otherwise, or when `url` does not resolve."""
    try:
        path = Path(parser.package_map().ResolveUrl(url))
    except RuntimeError:
        return None
    kind = path.suffix.lstrip(".").lower()
    if kind not in ("sdf", "urdf") or not path.is_file():
        return None
    text = path.read_text()
    if "<include" in text or any(
            not (m.group(1) or m.group(2)).strip().startswith(_ABSOLUTE_URI)
            for m in _MODEL_URI.finditer(text)):
        return None
    return text, kind


def _scoped_frame(plant: MultibodyPlant, name: str) -> Frame:
    """The frame `name` ("world", or "model::frame") of `plant`."""
    scoped = ScopedName.Parse(name)
    if not scoped.get_namespace():
        return plant.GetFrameByName(scoped.get_element())
    return plant.GetFrameByName(scoped.get_element(),
                                plant.GetModelInstanceByName(scoped.get_namespace()))


def _add_models_from_text(directives, plant, parser) -> bool:
    """ProcessModelDirectives for directives of only add_model (no default
    joint positions or free-body poses) and add_weld, with each model parsed
    from its file's text (`_model_text`): the same models, names and welds
    (Drake's add_weld is plant.WeldFrames), but sdformat takes ~1 ms for an SDF
    text and ~57 ms for the same SDF file. Adds nothing and returns False for
    any other directives."""
    steps = []
    for directive in directives.directives:
        others = [directive.add_collision_filter_group, directive.add_directives,
                  directive.add_frame, directive.add_model_instance]
        model, weld = directive.add_model, directive.add_weld
        if any(other is not None for other in others):
            return False
        if model is not None and weld is None and not model.default_joint_positions \
                and not model.default_free_body_pose:
            text = _model_text(parser, model.file)
            if text is None:
                return False
            steps.append((model.name, text))
        elif weld is not None and model is None:
            steps.append((None, weld))
        else:
            return False
    for index, (name, step) in enumerate(steps):
        if name is None:
            X_PC = RigidTransform() if step.X_PC is None else step.X_PC.GetDeterministicValue()
            plant.WeldFrames(_scoped_frame(plant, step.parent),
                             _scoped_frame(plant, step.child), X_PC)
            continue
        # Parsed under a prefix of its own, then named as the directive says,
        # so that the file's model name never meets an instance already added.
        model_parser = Parser(plant, f"impact_drake_directive_{index}")
        model_parser.package_map().AddMap(parser.package_map())
        instances = model_parser.AddModelsFromString(*step)
        if len(instances) != 1:
            raise RuntimeError(f"model '{name}' must hold exactly one model, "
                               f"found {len(instances)}")
        plant.RenameModelInstance(instances[0], name)
    return True
