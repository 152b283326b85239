// `Projector::project`: a world point to pixels through camera `c`; false where it is behind the
// near plane `near` (params.near, which callers read once, not per point). `precise` keeps the
// CPU's order of operations, so both sides agree.
bool project_px(CameraGpu c, vec3 p, float near, out vec2 uv) {
    precise float qx = ((c.rot0 * p.x + c.rot3 * p.y) + c.rot6 * p.z) + c.tx;
    precise float qy = ((c.rot1 * p.x + c.rot4 * p.y) + c.rot7 * p.z) + c.ty;
    precise float qz = ((c.rot2 * p.x + c.rot5 * p.y) + c.rot8 * p.z) + c.tz;
    uv = vec2(0.0);
    if (!(qz >= near)) return false;
    precise float x = qx / qz;
    precise float y = qy / qz;
    precise float xd, yd;
    if (c.fisheye != 0u) {
        precise float r = sqrt(x * x + y * y);
        if (r < 1e-8) {
            xd = x;
            yd = y;
        } else {
            precise float t = atan(r);
            precise float t2 = t * t;
            precise float td = t * (1.0 + t2 * (c.d0 + t2 * (c.d1 + t2 * (c.d2 + t2 * c.d3))));
            xd = x * td / r;
            yd = y * td / r;
        }
    } else {
        precise float r2 = x * x + y * y;
        precise float radial = 1.0 + r2 * (c.d0 + r2 * (c.d1 + r2 * c.d4));
        xd = x * radial + 2.0 * c.d2 * x * y + c.d3 * (r2 + 2.0 * x * x);
        yd = y * radial + c.d2 * (r2 + 2.0 * y * y) + 2.0 * c.d3 * x * y;
    }
    precise float u = c.fx * xd + c.skew * yd + c.cx;
    precise float v = c.fy * yd + c.cy;
    uv = vec2(u, v);
    return true;
}

// `Projector::project` then `raster::snap`: a world point to fixed-point pixels, UNPROJECTED
// behind the near plane or outside the guard band (params.guard_px, read once by the caller).
ivec2 project_snap(CameraGpu c, vec3 p, float near, float guard) {
    vec2 uv;
    if (!project_px(c, p, near, uv)) return ivec2(UNPROJECTED);
    precise float u = uv.x;
    precise float v = uv.y;
    if (!(abs(u) < guard && abs(v) < guard)) return ivec2(UNPROJECTED);
    precise float su = u * float(1 << SUBPIXEL_BITS) + 0.5;
    precise float sv = v * float(1 << SUBPIXEL_BITS) + 0.5;
    return ivec2(int(floor(su)), int(floor(sv)));
}
