/* defaultsurface.sl - surface used when none is bound: lit "from the eye",
 * ignoring light sources, brightest where the surface faces the camera.
 * Not among the RISpec 3.2 Appendix A listings; this is the conventional
 * Pixar defaultsurface (same as the renderer's built-in).
 */

surface
defaultsurface(
    float Kd = .8;
    float Ka = .2)
{
    float d = normalize(I) . normalize(N);

    Oi = Os;
    Ci = Os * Cs * (Ka + Kd * d * d);
}
