// Print the published Foxglove JSON schemas (npm @foxglove/schemas) as one JSON object.
import * as schemas from "@foxglove/schemas/jsonschema.js";
const wanted = ["FrameTransforms", "SceneUpdate", "Grid"];
console.log(JSON.stringify(Object.fromEntries(wanted.map((name) => [`foxglove.${name}`, schemas[name]]))));
