// The part of three.js the viewer uses, bundled by scripts/vendor-ui into vendor/three.min.js
// (esbuild, minified, tree-shaken). Add a name here when src/viewer.js needs a new one.
export {
  ArrowHelper, BoxGeometry, BufferAttribute, BufferGeometry, Color, ConeGeometry,
  DoubleSide, EdgesGeometry, GridHelper, Group,
  LineBasicMaterial, LineSegments, Matrix4, Mesh, MeshBasicMaterial,
  PerspectiveCamera, PlaneGeometry, Raycaster, Scene, SphereGeometry, Vector2, Vector3,
  WebGLRenderer, REVISION,
} from 'three';
export { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
