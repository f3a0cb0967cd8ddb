"""The VRML97 node set (ISO/IEC 14772-1, section 6): node type in, the fields VRML97 gives it out.

X3D adds nodes and fields that a VRML97 browser rejects; the X3D -> VRML97
conversion keeps only what is listed here (plus the scene's own PROTOs).
Event names (set_x, x_changed) are not listed: they follow from the fields.
"""

from __future__ import annotations

_GROUP = "addChildren removeChildren children bboxCenter bboxSize"
_INTERP = "set_fraction key keyValue"
_TEXTURE = "repeatS repeatT"

_TABLE = {
    "Anchor": f"{_GROUP} description parameter url",
    "Appearance": "material texture textureTransform",
    "AudioClip": "description loop pitch startTime stopTime url",
    "Background": "set_bind groundAngle groundColor backUrl bottomUrl frontUrl leftUrl rightUrl "
                  "topUrl skyAngle skyColor",
    "Billboard": f"{_GROUP} axisOfRotation",
    "Box": "size",
    "Collision": f"{_GROUP} collide proxy",
    "Color": "color",
    "ColorInterpolator": _INTERP,
    "Cone": "bottomRadius height side bottom",
    "Coordinate": "point",
    "CoordinateInterpolator": _INTERP,
    "Cylinder": "bottom height radius side top",
    "CylinderSensor": "autoOffset diskAngle enabled maxAngle minAngle offset",
    "DirectionalLight": "ambientIntensity color direction intensity on",
    "ElevationGrid": "set_height color normal texCoord height ccw colorPerVertex creaseAngle "
                     "normalPerVertex solid xDimension xSpacing zDimension zSpacing",
    "Extrusion": "set_crossSection set_orientation set_scale set_spine beginCap ccw convex "
                 "creaseAngle crossSection endCap orientation scale solid spine",
    "Fog": "color fogType visibilityRange set_bind",
    "FontStyle": "family horizontal justify language leftToRight size spacing style topToBottom",
    "Group": _GROUP,
    "ImageTexture": f"url {_TEXTURE}",
    "IndexedFaceSet": "set_colorIndex set_coordIndex set_normalIndex set_texCoordIndex color coord "
                      "normal texCoord ccw colorIndex colorPerVertex convex coordIndex creaseAngle "
                      "normalIndex normalPerVertex solid texCoordIndex",
    "IndexedLineSet": "set_colorIndex set_coordIndex color coord colorIndex colorPerVertex coordIndex",
    "Inline": "url bboxCenter bboxSize",
    "LOD": "level center range",
    "Material": "ambientIntensity diffuseColor emissiveColor shininess specularColor transparency",
    "MovieTexture": f"loop speed startTime stopTime url {_TEXTURE}",
    "NavigationInfo": "set_bind avatarSize headlight speed type visibilityLimit",
    "Normal": "vector",
    "NormalInterpolator": _INTERP,
    "OrientationInterpolator": _INTERP,
    "PixelTexture": f"image {_TEXTURE}",
    "PlaneSensor": "autoOffset enabled maxPosition minPosition offset",
    "PointLight": "ambientIntensity attenuation color intensity location on radius",
    "PointSet": "color coord",
    "PositionInterpolator": _INTERP,
    "ProximitySensor": "center size enabled",
    "ScalarInterpolator": _INTERP,
    "Script": "url directOutput mustEvaluate",
    "Shape": "appearance geometry",
    "Sound": "direction intensity location maxBack maxFront minBack minFront priority source spatialize",
    "Sphere": "radius",
    "SphereSensor": "autoOffset enabled offset",
    "SpotLight": "ambientIntensity attenuation beamWidth color cutOffAngle direction intensity "
                 "location on radius",
    "Switch": "choice whichChoice",
    "Text": "string fontStyle length maxExtent",
    "TextureCoordinate": "point",
    "TextureTransform": "center rotation scale translation",
    "TimeSensor": "cycleInterval enabled loop startTime stopTime",
    "TouchSensor": "enabled",
    "Transform": f"{_GROUP} center rotation scale scaleOrientation translation",
    "Viewpoint": "set_bind fieldOfView jump orientation position description",
    "VisibilitySensor": "center enabled size",
    "WorldInfo": "info title",
}

VRML97_NODES: dict[str, frozenset[str]] = {name: frozenset(f.split()) for name, f in _TABLE.items()}

# X3D field name -> VRML97 name where X3D renamed a VRML97 field.
X3D_TO_VRML97_FIELD: dict[tuple[str, str], str] = {
    ("Collision", "enabled"): "collide",
    ("LOD", "children"): "level",
    ("Switch", "children"): "choice",
}
VRML97_TO_X3D_FIELD: dict[tuple[str, str], str] = {
    (node, vrml): x3d for (node, x3d), vrml in X3D_TO_VRML97_FIELD.items()
}
