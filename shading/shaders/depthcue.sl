/* depthcue.sl - blends the ray color toward a background color (and the
 * opacity toward opaque) linearly with camera depth between mindistance
 * and maxdistance. Written from RISpec 3.2 Appendix A (A.4, "Depth cue").
 */

volume
depthcue(
    float mindistance = 0;
    float maxdistance = 1;
    color background = 0)
{
    float d;

    d = clamp((depth(P) - mindistance) / (maxdistance - mindistance), 0.0, 1.0);
    Ci = mix(Ci, background, d);
    Oi = mix(Oi, color(1, 1, 1), d);
}
