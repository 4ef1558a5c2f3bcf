/* The irradiance under a square light of side 2a and radiance 1 at height H, behind a square
 * occluder of side b at height Ho: the light's form factor less that of the occluder's
 * shadow on the light's plane (its projection from the point, H / Ho times its size about
 * the point). Form factors of rectangles parallel to the receiver, in closed form. */

/* The integral of cos cos / d^2 over [0, X] x [0, Y] at height h (odd in X and in Y). */
float corner(float X; float Y; float h)
{
    float x = X / h, y = Y / h;
    float a = sqrt(x * x + 1), b = sqrt(y * y + 1);
    return 0.5 * (x / a * atan(y / a) + y / b * atan(x / b));
}

/* The same over [x0, x1] x [y0, y1], seen from (px, py). */
float rectangle(float x0; float x1; float y0; float y1; float px; float py; float h)
{
    float f = 0;
    if (x1 > x0 && y1 > y0)
        f = corner(x1 - px, y1 - py, h) - corner(x0 - px, y1 - py, h)
          - corner(x1 - px, y0 - py, h) + corner(x0 - px, y0 - py, h);
    return f;
}

surface penumbra(float a = 0.5; float H = 1; float b = 0.4; float Ho = 0.5)
{
    float px = xcomp(P), py = ycomp(P);
    float s = H / Ho;
    float ox0 = px + (-b / 2 - px) * s, ox1 = px + (b / 2 - px) * s;
    float oy0 = py + (-b / 2 - py) * s, oy1 = py + (b / 2 - py) * s;
    float full = rectangle(-a, a, -a, a, px, py, H);
    float hidden = rectangle(max(-a, ox0), min(a, ox1), max(-a, oy0), min(a, oy1), px, py, H);
    Ci = full - hidden;
    Oi = 1;
}
