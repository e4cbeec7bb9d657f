"""kiln: texture baking and UV atlases.

The same library the ``kiln`` command line runs: the same inputs and settings give byte-identical
files. Keyword arguments are the CLI's flags with ``-`` as ``_`` and the same defaults.

    import kiln
    low = kiln.load("bunny_low.obj")
    kiln.param(low, size=1024)                      # writes UV set 0 into `low`
    result = kiln.bake(low, ["normal", "ao"], high="bunny.obj", size=1024)
    result.maps["ao"]                               # float32 H×W×C numpy array, row 0 at the top
    result.write("out")                             # the files `kiln bake --out out` writes

Long calls release the GIL. ``progress(stage, fraction)`` is called during the run; returning
``False`` stops it with ``kiln.Cancelled`` and nothing is written. Failures raise ``kiln.Error``
(a ``RuntimeError``) with the library's one-line message; malformed arguments raise
``ValueError`` or ``TypeError``.
"""

import warnings as _warnings

from ._kiln import (  # noqa: F401
    BakeResult,
    Cancelled,
    Error,
    Model,
    Object,
    Scene,
    __version__,
    load,
    map_names,
    read_image,
    write_image,
)
from . import _kiln

__all__ = [
    "__version__", "Error", "Cancelled", "Model", "Object", "Scene", "BakeResult",
    "load", "load_scene", "param", "bake", "bake_scene", "read_image", "write_image", "map_names",
]


def param(model, method="lscm", size=1024, padding=4, lightmap=False, *, texels_per_unit=None,
          max_stretch=4.0, reparam=False, uv_set=None, center=None, axis=(0, 0, 1), threads=None,
          progress=None, pack_rotate="free", pack_effort=None):
    """``kiln param``: gives `model` UVs (UV set 0, or 1 with `lightmap`; `uv_set` to choose).

    method: lscm, arap, conformal, authalic, mvc, box (atlases) or spherical, cylindrical,
    planar (projections). size: N, "WxH" or (W, H). Objects that already have the UV set keep it
    unless `reparam`. pack_rotate: free, 90 or none; pack_effort (1..64, default 8): placement
    orders the packer tries up to 8, above 8 also two look-ahead placement rules (from 8 with
    pack_rotate none or 90) and 100 ruin-and-recreate steps per unit. The model is changed only when the call succeeds. Returns the report of
    ``kiln param --report`` as a dict (charts, utilization, stretch, ...); the run's warnings are
    issued as RuntimeWarning.
    """
    if not isinstance(model, Model):
        raise TypeError("param: expected a kiln.Model (kiln.load(path) or Model.from_arrays)")
    report, warnings = _kiln._param(model, dict(
        method=method, size=size, padding=padding, lightmap=lightmap, texels_per_unit=texels_per_unit,
        max_stretch=max_stretch, reparam=reparam, uv_set=uv_set, center=center, axis=axis,
        threads=threads, progress=progress, pack_rotate=pack_rotate, pack_effort=pack_effort))
    for w in warnings:
        _warnings.warn(w, RuntimeWarning, stacklevel=2)
    return report


def bake(low, maps, *, high=None, size=1024, supersample=1, padding=4, padding_mode="flood",
         stitch_seams=0, uv_set=0, cage=None, extrusion=None, max_distance=None, front=None,
         back=None, relative=False, normal_y="+", channels=3, high_normal_map="on", height_range=None,
         ao_distance=0, samples=None, target_error=None, target_rmse=None, max_samples=1024,
         error_map=False, curvature_scale=0, id_by="object", high_texture=None, filter="bilinear",
         pairs=None, solid="fbm", solid_frequency=4.0, solid_octaves=5, solid_lacunarity=2.0,
         solid_gain=0.5, solid_seed=0, solid_colors=None, solid_axis=(0, 0, 1), rd_feed=0.0367,
         rd_kill=0.0649, rd_scale=0.1, rd_seed=0, udim=False,
         split_by=None, threads=None, progress=None, seed=0, denoise=False, ao_footprint=0.5):
    """``kiln bake --low``: bakes geometry maps of `low` (a kiln.Model or a mesh path).

    maps: a list of names or "normal,ao" (kiln.map_names()). high, cage: a Model or a path. Rays:
    `extrusion`/`max_distance` (Blender's selected-to-active), or `front`/`back` (default 0.02
    each, relative to the high's bounding-box diagonal; absolute when given unless `relative`),
    or a `cage`. samples: hemisphere rays per texel (default 64), or adaptive with
    `target_error` or `target_rmse` (at most `max_samples`). height_range: (lo, hi).
    channels: 2 makes the tangent-space normal map two-channel (x, y; ``--channels 2``).
    high_normal_map: "on"/"off" (or True/False): composite the high's own normal textures into
    normal and normal-object. pairs: ["LOW=HIGH", ...] or [(low, high), ...]. solid_*: the
    "solid" map's pattern and parameters (solid_colors: ((r, g, b), (r, g, b)), linear).
    rd_*: the "reaction-diffusion" map's feed, kill, wavelength in world units and seed.
    udim: one image per occupied UDIM tile; split_by="material": one set of maps per material
    (``--udim``, ``--split-by``); the result's maps are then keyed by their file's path without
    extension ("wood/normal.1002"). seed: another scrambling of ao's rays; denoise: ao's rays in
    two halves, the map denoised, the error before and after in the report's "denoise" for the
    map (``--seed``, ``--denoise``); with `target_rmse`, in rounds until the denoised map's
    estimated error is below it. ao_footprint: ao's rays leave from points spread over this many
    texels, carried onto the surface hit, as Cycles bakes; 0 = the texel centre's point
    (``--ao-footprint``). Returns a kiln.BakeResult.
    """
    return _kiln._bake(low, high, cage, maps, dict(
        size=size, supersample=supersample, padding=padding, padding_mode=padding_mode,
        stitch_seams=stitch_seams, uv_set=uv_set, extrusion=extrusion, max_distance=max_distance,
        front=front, back=back, relative=relative, normal_y=normal_y, channels=channels,
        high_normal_map=high_normal_map, height_range=height_range, ao_distance=ao_distance, ao_footprint=ao_footprint, samples=samples,
        target_error=target_error, target_rmse=target_rmse, max_samples=max_samples, error_map=error_map,
        curvature_scale=curvature_scale, id_by=id_by, high_texture=high_texture, filter=filter,
        pairs=pairs, solid=solid, solid_frequency=solid_frequency, solid_octaves=solid_octaves,
        solid_lacunarity=solid_lacunarity, solid_gain=solid_gain, solid_seed=solid_seed,
        solid_colors=solid_colors, solid_axis=solid_axis, rd_feed=rd_feed, rd_kill=rd_kill,
        rd_scale=rd_scale, rd_seed=rd_seed, udim=udim, split_by=split_by,
        threads=threads, progress=progress, seed=seed, denoise=denoise))


def load_scene(path, env=None, env_color=None, env_intensity=None, env_rotation=None):
    """A lit scene: .json (kiln's scene schema), .gltf/.glb (KHR_lights_punctual) or a bare mesh
    (no lights). env: an equirectangular .hdr/.exr; env_color: uniform radiance (r, g, b);
    env_intensity, env_rotation (degrees about +Y) override the file's."""
    return _kiln._load_scene(path, dict(env=env, env_color=env_color, env_intensity=env_intensity,
                                        env_rotation=env_rotation))


def bake_scene(scene, maps=("irradiance", "lightmap"), *, env=None, env_color=None,
               env_intensity=None, env_rotation=None, bounces=2, direct_only=False,
               indirect_only=False, per_light=False, per_object=False, directional=False,
               leaks="move", leak_distance=1.0, samples=64, target_error=None, target_rmse=None,
               max_samples=1024, error_map=False, uv_set=None, size=1024, supersample=1, padding=4,
               padding_mode="flood", stitch_seams=0, threads=None, progress=None, seed=0,
               denoise=False, footprint=0.5):
    """``kiln bake --scene``: irradiance and light maps of a lit scene.

    scene: a kiln.Scene, a path (.json/.gltf/.glb scene, or a mesh lit only by `env`/`env_color`)
    or a kiln.Model. uv_set: None chooses TEXCOORD_1 when every receiver has it, else generates
    it (BakeResult.message says which). samples per texel, or adaptive with `target_error`
    (per texel, relative) or `target_rmse` (the map's RMS relative error; with denoise, the
    denoised map's, in rounds listed in the report's "denoise"), at most `max_samples`. seed:
    another scrambling of the samples. denoise: the samples in two halves, the maps denoised,
    the error before and after in the report's "denoise". footprint: each texel's light gathered at points spread over this many texels,
    as Cycles bakes (``--light-footprint``; 0.5 matches it). Returns a kiln.BakeResult.
    """
    return _kiln._bake_scene(scene, maps, dict(
        env=env, env_color=env_color, env_intensity=env_intensity, env_rotation=env_rotation,
        bounces=bounces, direct_only=direct_only, indirect_only=indirect_only,
        per_light=per_light, per_object=per_object, directional=directional, leaks=leaks,
        leak_distance=leak_distance, samples=samples, target_error=target_error,
        target_rmse=target_rmse, max_samples=max_samples, error_map=error_map, uv_set=uv_set, size=size,
        supersample=supersample, padding=padding, padding_mode=padding_mode,
        stitch_seams=stitch_seams, threads=threads, progress=progress, seed=seed, denoise=denoise,
        footprint=footprint))
