"""Identified models on disk: :func:`save_model` writes JSON (SI units), :func:`load_model`
reads it.

A file holds the friction model (LuGre or DirectionalLuGre), the cart, the offset force, the
parameter table with its intervals and verdicts, the fit on each record, the notes, the
settings of the fit and any metadata the writer adds. :func:`model_document` and
:func:`model_from_document` are the same conversion without a file.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..params import Cart, DirectionalLuGre, LuGre, validate_number
from .output_error import Identification

__all__ = ["MODEL_FORMAT", "IdentifiedModel", "model_document", "model_from_document",
           "save_model", "load_model"]


#: Format tag of :func:`save_model` files.
MODEL_FORMAT: str = "frictionlib.identified_model"


@dataclass(frozen=True)
class IdentifiedModel:
    """A model read back by :func:`load_model`.

    Attributes
    ----------
    friction : LuGre or DirectionalLuGre
        Usable by :func:`frictionlib.simulate`.
    cart : Cart
    offset : float
        Constant force opposing the drive [N].
    parameters : tuple of dict
        The parameter table as saved (estimate, se, interval, verdict, why;
        ``None`` where a number is unbounded).
    fits : tuple of dict
        Fit metrics on the estimation records.
    notes : tuple of str
    settings : dict
    metadata : dict
        Anything the writer added (e.g. the checksum of the data it came from).
    """

    friction: LuGre | DirectionalLuGre
    cart: Cart
    offset: float = 0.0
    parameters: tuple[dict[str, Any], ...] = ()
    fits: tuple[dict[str, Any], ...] = ()
    notes: tuple[str, ...] = ()
    settings: dict[str, Any] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)


def _json_number(v: Any) -> Any:
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


def _friction_dict(friction: LuGre | DirectionalLuGre) -> dict[str, Any]:
    keys = ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs", "delta")
    if isinstance(friction, DirectionalLuGre):
        return {"type": "DirectionalLuGre",
                "positive": {k: getattr(friction.positive, k) for k in keys},
                "negative": {k: getattr(friction.negative, k) for k in keys}}
    if isinstance(friction, LuGre):
        return {"type": "LuGre", **{k: getattr(friction, k) for k in keys}}
    raise ValueError(f"save_model: friction {friction!r} is not a LuGre or DirectionalLuGre")


def save_model(model: Identification | IdentifiedModel | LuGre | DirectionalLuGre,
               path: str | Path, *, cart: Cart | None = None, offset: float = 0.0,
               metadata: dict[str, Any] | None = None) -> Path:
    """Write an identified model to a JSON file (SI units).

    Parameters
    ----------
    model : Identification, IdentifiedModel, LuGre or DirectionalLuGre
        With a bare friction model, ``cart`` (default :class:`Cart`) and
        ``offset`` [N] complete it.
    path : str or Path
        The file to write.
    metadata : dict, optional
        JSON-ready extra information, read back as ``IdentifiedModel.metadata``.

    Returns
    -------
    Path

    Examples
    --------
    >>> import tempfile, os
    >>> from frictionlib import LuGre
    >>> path = save_model(LuGre(), os.path.join(tempfile.mkdtemp(), "m.json"))
    >>> load_model(path).friction == LuGre()
    True
    """
    path = Path(path)
    doc = model_document(model, cart=cart, offset=offset, metadata=metadata)
    path.write_text(json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False) + "\n",
                    encoding="utf-8")
    return path


def model_document(model: Identification | IdentifiedModel | LuGre | DirectionalLuGre, *,
                   cart: Cart | None = None, offset: float = 0.0,
                   metadata: dict[str, Any] | None = None) -> dict[str, Any]:
    """The JSON-ready document :func:`save_model` writes (same arguments, no file).

    Examples
    --------
    >>> doc = model_document(LuGre(), metadata={"note": "thesis §5.4"})
    >>> doc["format"], doc["friction"]["type"], doc["cart"]["m"]
    ('frictionlib.identified_model', 'LuGre', 2.0)
    """
    if isinstance(model, Identification):
        params = [{"name": n, **{k: _json_number(v) for k, v in row.items()}}
                  for n, row in model.parameters.iterrows()]
        fits = [{"record": n, **{k: _json_number(v) for k, v in row.items()}}
                for n, row in model.fits.iterrows()]
        settings = {k: v for k, v in model.settings.items() if k != "fixed"}
        settings["fixed"] = dict(model.settings.get("fixed", {}))
        friction, cart_, off, notes = model.friction, model.cart, model.offset, model.notes
    elif isinstance(model, IdentifiedModel):
        params, fits, settings = list(model.parameters), list(model.fits), dict(model.settings)
        friction, cart_, off, notes = model.friction, model.cart, model.offset, model.notes
    else:
        friction, cart_, off = model, Cart() if cart is None else cart, offset
        params, fits, settings, notes = [], [], {}, ()
    if not isinstance(cart_, Cart):
        raise ValueError(f"save_model: cart = {cart_!r} is not a Cart")
    doc = {"format": MODEL_FORMAT, "version": 1, "friction": _friction_dict(friction),
           "cart": {"m": cart_.m, "K": cart_.K, "u_max": cart_.u_max},
           "offset": float(validate_number("save_model", "offset", off, allowed="in N")),
           "parameters": params, "fits": fits, "notes": list(notes),
           "settings": {k: _json_number(v) for k, v in settings.items()},
           "metadata": dict(metadata or (model.metadata if isinstance(model, IdentifiedModel)
                                         else {}))}
    return doc


def load_model(path: str | Path) -> IdentifiedModel:
    """Read a model written by :func:`save_model`.

    Returns
    -------
    IdentifiedModel

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If it is not a model file of this format (the message says what is wrong).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"load_model: {path} not found")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"load_model: {path} is not JSON ({exc})") from None
    return model_from_document(doc, f"load_model: {path}")


def model_from_document(doc: Any, owner: str = "model_from_document") -> IdentifiedModel:
    """The :class:`IdentifiedModel` of a document of :func:`model_document` (or a read file).

    Raises
    ------
    ValueError
        If it is not a model document of this format (the message starts with ``owner``).

    Examples
    --------
    >>> model_from_document(model_document(LuGre())).friction == LuGre()
    True
    """
    if not isinstance(doc, dict) or doc.get("format") != MODEL_FORMAT:
        raise ValueError(f"{owner} is not a {MODEL_FORMAT} file (written by "
                         "identification.save_model)")
    fr = doc["friction"]
    friction: LuGre | DirectionalLuGre
    if fr.get("type") == "DirectionalLuGre":
        friction = DirectionalLuGre(LuGre(**fr["positive"]), LuGre(**fr["negative"]))
    elif fr.get("type") == "LuGre":
        friction = LuGre(**{k: v for k, v in fr.items() if k != "type"})
    else:
        raise ValueError(f"{owner}: unknown friction type {fr.get('type')!r}")
    return IdentifiedModel(friction=friction, cart=Cart(**doc["cart"]),
                           offset=float(doc.get("offset", 0.0)),
                           parameters=tuple(doc.get("parameters", ())),
                           fits=tuple(doc.get("fits", ())), notes=tuple(doc.get("notes", ())),
                           settings=dict(doc.get("settings", {})),
                           metadata=dict(doc.get("metadata", {})))
